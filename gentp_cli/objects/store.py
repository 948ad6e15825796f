"""Writing the library folder: per-instance mesh files, manifest entries, sets, the manifest.

Layout under the library folder::

    objects/<name>/visual.obj        the render mesh (object frame: bottom-centre origin, Z up)
    objects/<name>/collision_<k>.obj one convex hull per file
    manifest.json                    instances, sets and provenance (written atomically)
    imports.json                     user-imported instances, kept across rebuilds
    cache/coacd/<key>/               cached CoACD parts
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any, Iterable

import trimesh

from ..provenance import atomic_write_bytes, git_revision, now_iso, sha256_bytes, write_json
from .catalog import CATEGORIES, SET_NAMES, SHARED
from .manifest import MANIFEST, SCHEMA_VERSION
from .meshes import obj_text

OBJECTS = "objects"
IMPORTS = "imports.json"


def write_if_changed(path: Path, data: bytes) -> bool:
    """Write ``data`` atomically unless the file already holds exactly these bytes."""
    if path.is_file() and path.stat().st_size == len(data) and path.read_bytes() == data:
        return False
    atomic_write_bytes(path, data)
    return True


def write_instance_files(root: Path, name: str, visual: trimesh.Trimesh,
                         parts: list[trimesh.Trimesh]) -> tuple[str, list[str], str]:
    """Write an instance's visual and collision OBJs; returns (visual, collision paths, visual sha256).

    Paths are relative to ``root``; stale ``collision_<k>.obj`` files from an earlier build are removed.
    """
    folder = Path(root) / OBJECTS / name
    folder.mkdir(parents=True, exist_ok=True)
    vis_bytes = obj_text(visual, normals=True, header=f"gentp visual {name}").encode("utf-8")
    write_if_changed(folder / "visual.obj", vis_bytes)
    collision = []
    for k, part in enumerate(parts):
        data = obj_text(part, normals=False, header=f"gentp collision {name} part {k}").encode("utf-8")
        write_if_changed(folder / f"collision_{k}.obj", data)
        collision.append(f"{OBJECTS}/{name}/collision_{k}.obj")
    for stale in folder.glob("collision_*.obj"):
        if f"{OBJECTS}/{name}/{stale.name}" not in collision:
            stale.unlink()
    return f"{OBJECTS}/{name}/visual.obj", collision, sha256_bytes(vis_bytes)


def make_entry(*, name: str, category: str, split: str, kind: str, visual_mesh: trimesh.Trimesh,
               mass: float, color: Iterable[float], visual: str, collision: list[str], concave: bool,
               source: str, sha256: str, grasp_point: Iterable[float] | None) -> dict[str, Any]:
    """One manifest instance entry (only stable fields, so unchanged builds give identical bytes)."""
    return {
        "name": name, "category": category, "split": split, "kind": kind,
        "extents": [round(float(v), 6) for v in visual_mesh.extents],
        "mass": round(float(mass), 4), "color": [round(float(c), 4) for c in color],
        "visual": visual, "collision": list(collision), "concave": bool(concave), "source": source,
        "sha256": sha256,
        "grasp_point": None if grasp_point is None else [round(float(v), 6) for v in grasp_point],
    }


def make_sets(instances: dict[str, dict[str, Any]]) -> dict[str, list[str]]:
    """Object sets from instance splits: each set holds its split's instances plus the shared ones."""
    shared = [n for n, e in instances.items() if e["split"] == SHARED]
    sets = {}
    for set_name in SET_NAMES:
        own = [n for n, e in instances.items() if e["split"] == set_name]
        sets[set_name] = sorted(own, key=lambda n: CATEGORIES.index(instances[n]["category"])) + shared
    return sets


def instances_digest(instances: dict[str, dict[str, Any]]) -> str:
    """sha256 of the canonical JSON of the instance entries (equal when nothing changed)."""
    return sha256_bytes(json.dumps(instances, sort_keys=True, separators=(",", ":")).encode("utf-8"))


def write_manifest(root: Path, instances: dict[str, dict[str, Any]], sets: dict[str, list[str]],
                   generator_version: str, extra: dict[str, Any] | None = None) -> Path:
    """Write ``manifest.json`` atomically; volatile fields (time, revision) are top-level only."""
    manifest = {
        "schema_version": SCHEMA_VERSION, "generator_version": generator_version,
        "revision": git_revision(), "built_at": now_iso(),
        "instances_sha256": instances_digest(instances), "instances": instances, "sets": sets,
    }
    manifest.update(extra or {})
    path = Path(root) / MANIFEST
    write_json(path, manifest)
    return path


def read_imports(root: Path) -> dict[str, dict[str, Any]]:
    """Imported instances recorded in ``imports.json`` (name -> record), in import order."""
    path = Path(root) / IMPORTS
    if not path.is_file():
        return {}
    return dict(json.loads(path.read_text()).get("imports", {}))


def write_imports(root: Path, imports: dict[str, dict[str, Any]]) -> None:
    """Write ``imports.json`` atomically, keeping insertion order."""
    text = json.dumps({"schema_version": SCHEMA_VERSION, "imports": imports}, indent=2) + "\n"
    atomic_write_bytes(Path(root) / IMPORTS, text.encode("utf-8"))


def remove_stale_objects(root: Path, keep: Iterable[str]) -> list[str]:
    """Delete ``objects/<name>/`` folders of instances no longer in the library; returns their names."""
    keep = set(keep)
    removed = []
    base = Path(root) / OBJECTS
    if not base.is_dir():
        return removed
    for folder in sorted(base.iterdir()):
        if folder.is_dir() and folder.name not in keep and (folder / "visual.obj").is_file():
            shutil.rmtree(folder)
            removed.append(folder.name)
    return removed
