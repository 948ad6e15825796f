"""``gentp assets import``: add a user's mesh to the library, scaled and decomposed like the rest.

The mesh is read with trimesh (a GLB/glTF scene is concatenated and turned from glTF's Y-up to
Z-up; OBJ, STL and PLY are taken as Z-up), moved to the bottom-centre convention, scaled
uniformly to a plausible size for its category (and, for graspable categories, so its narrow
horizontal side fits the gripper), decomposed (CoACD unless it is nearly convex), and recorded
in ``imports.json`` so that ``gentp assets build`` keeps it.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

from ..errors import UserError
from ..paths import assets_dir
from ..provenance import sha256_file
from .catalog import CATEGORIES, SET_NAMES, catalog, mass_for
from .colors import MIN_DISTANCE_FROM_COOKED, distance_to_cooked
from .decompose import decompose_piece, params_for
from .manifest import read_manifest
from .meshes import bottom_centre_offset, hull, quantize, read_obj
from .shape import COACD, HULL
from .store import (OBJECTS, make_entry, make_sets, read_imports, write_imports, write_instance_files,
                    write_manifest)

MESH_SUFFIXES = (".obj", ".glb", ".gltf", ".stl", ".ply", ".off")
NAME_RE = re.compile(r"^[A-Za-z0-9_-]{1,64}$")
# Largest extent after import (metres), per category.
TARGET_SIZE = {"food": 0.07, "household": 0.09, "bowl": 0.15, "towel": 0.16, "pan": 0.30}
# Categories picked top-down: the narrow horizontal side must fit the open gripper.
GRASP_WIDTH = {"food": 0.060, "household": 0.060, "towel": 0.060}
DEFAULT_COLOR = {"food": (0.90, 0.62, 0.30, 1.0), "household": (0.60, 0.70, 0.85, 1.0),
                 "bowl": (0.93, 0.93, 0.90, 1.0), "towel": (0.95, 0.95, 0.92, 1.0), "pan": (0.22, 0.22, 0.24, 1.0)}
CONVEX_RATIO = 0.9  # volume / hull volume at or above this: one convex hull is enough


def validate_import_args(mesh: Path, category: str, name: str, split: str) -> Path:
    """Check the import arguments; returns the mesh path made absolute. UserError on bad input."""
    if category not in CATEGORIES:
        raise UserError(f"unknown category {category!r}: valid categories are {', '.join(CATEGORIES)}")
    if split not in SET_NAMES:
        raise UserError(f"unknown split {split!r}: valid splits are {', '.join(SET_NAMES)}")
    if not NAME_RE.match(name or ""):
        raise UserError(f"bad instance name {name!r}: use 1-64 letters, digits, '_' or '-'")
    if name in {s.name for s in catalog()}:
        raise UserError(f"instance name {name!r} is already used by a procedural instance: choose another name")
    path = Path(mesh).expanduser()
    if not path.exists():
        raise UserError(f"mesh file {path} does not exist: give an OBJ, GLB, STL or PLY file")
    if not path.is_file():
        raise UserError(f"mesh path {path} is not a file: give an OBJ, GLB, STL or PLY file")
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise UserError(f"mesh file {path} has suffix {path.suffix or '(none)'!r}: "
                        f"supported are {', '.join(MESH_SUFFIXES)}")
    return path.resolve()


def load_user_mesh(path: Path) -> trimesh.Trimesh:
    """Read a mesh file as one Z-up triangle mesh; UserError when unreadable or without faces."""
    try:
        loaded = trimesh.load(str(path), force="mesh", process=True)
    except Exception as exc:  # trimesh raises many types for malformed files
        raise UserError(f"cannot read {path} as a mesh ({type(exc).__name__}: {exc}): "
                        f"give a valid OBJ, GLB, STL or PLY file") from None
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise UserError(f"mesh file {path} has no faces: give a triangle or polygon mesh (not a point cloud)")
    mesh = loaded
    if path.suffix.lower() in (".glb", ".gltf"):
        mesh.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2.0, [1.0, 0.0, 0.0]))
    mesh.remove_unreferenced_vertices()
    if float(np.min(mesh.extents)) <= 0 or not np.all(np.isfinite(mesh.vertices)):
        raise UserError(f"mesh file {path} is flat or has invalid vertices (extents {mesh.extents.tolist()}): "
                        f"give a solid mesh")
    return mesh


def import_scale(extents: np.ndarray, category: str) -> float:
    """The uniform scale that gives ``category``'s size (and graspable width where needed)."""
    scale = TARGET_SIZE[category] / float(np.max(extents))
    if category in GRASP_WIDTH:
        scale = min(scale, GRASP_WIDTH[category] / float(np.min(extents[:2])))
    return scale


def normalise(mesh: trimesh.Trimesh, category: str) -> tuple[trimesh.Trimesh, float]:
    """The mesh scaled for its category with its bounding-box bottom centre at the origin."""
    out = mesh.copy()
    out.apply_translation(bottom_centre_offset(out.bounds))
    scale = import_scale(out.extents, category)
    out.apply_scale(scale)
    if out.is_watertight and out.volume < 0:
        out.invert()
    return quantize(out), scale


def choose_method(mesh: trimesh.Trimesh) -> tuple[str, float]:
    """COACD unless the closed mesh fills at least 90% of its convex hull; also returns the ratio."""
    if not mesh.is_watertight or mesh.volume <= 0:
        return COACD, 0.0
    ratio = float(mesh.volume / hull(mesh.vertices).volume)
    return (HULL if ratio >= CONVEX_RATIO else COACD), ratio


def _color(mesh: trimesh.Trimesh, category: str) -> tuple[float, ...]:
    """The mesh's own main colour when it has one (and it is not cooked-brown food), else a default."""
    try:
        if mesh.visual.kind in ("face", "vertex"):
            rgba = tuple(round(float(c) / 255.0, 4) for c in mesh.visual.main_color)
            if category != "food" or distance_to_cooked(rgba) >= MIN_DISTANCE_FROM_COOKED:
                return rgba[:3] + (1.0,)
    except Exception:
        pass
    return DEFAULT_COLOR[category]


def _mass(mesh: trimesh.Trimesh, category: str) -> float:
    """Mass from the closed volume, or from half the hull volume for an open mesh."""
    volume = mesh.volume if mesh.is_watertight and mesh.volume > 0 else 0.5 * hull(mesh.vertices).volume
    return mass_for(category, None, volume)


def _entry_from_record(root: Path, record: dict[str, Any], visual: trimesh.Trimesh, cache: Path,
                       force: bool) -> dict[str, Any]:
    """Decompose an imported visual mesh by its recorded method and build its manifest entry."""
    parts, _cached = decompose_piece(visual, record["method"], params_for("import"), cache, force)
    rel_visual, collision, sha = write_instance_files(root, record["name"], visual, parts)
    return make_entry(name=record["name"], category=record["category"], split=record["split"], kind="imported",
                      visual_mesh=visual, mass=record["mass"], color=record["color"], visual=rel_visual,
                      collision=collision, concave=record["method"] == COACD, source=record["source"],
                      sha256=sha, grasp_point=None)


def rebuild_imports(root: Path, taken: set[str], cache: Path, force: bool) -> dict[str, dict[str, Any]]:
    """Manifest entries for every recorded import whose stored visual mesh is still there."""
    out = {}
    for name, record in read_imports(root).items():
        path = Path(root) / OBJECTS / name / "visual.obj"
        if name in taken or not path.is_file():
            why = "its name is now a procedural instance" if name in taken else f"{path} is missing"
            print(f"warning: dropping imported instance {name!r}: {why}")
            continue
        out[name] = _entry_from_record(root, record, read_obj(path.read_text()), cache, force)
    return out


# Graspable ranges (narrow horizontal side max, height min, height max) the procedural objects meet.
GRASP_RANGE = {"food": (0.065, 0.025, 0.07), "household": (0.065, 0.04, 0.12)}


def grasp_warning(category: str, extents: list[float]) -> str | None:
    """A warning when an imported object falls outside its category's top-down-graspable range."""
    if category not in GRASP_RANGE:
        return None
    width, lo, hi = GRASP_RANGE[category]
    narrow, height = min(extents[:2]), extents[2]
    if narrow <= width and lo <= height <= hi:
        return None
    return (f"warning: {category} objects are usually {lo}-{hi} m tall with a side of at most {width} m; "
            f"this one is {height:.3f} m tall and {narrow:.3f} m across, so top-down grasps may fail")


def run_assets_import(mesh: Path, category: str, name: str, split: str, out: Path | None = None) -> None:
    """``gentp assets import``: scale, decompose and register one user mesh in the library."""
    path = validate_import_args(mesh, category, name, split)
    root = Path(out) if out is not None else assets_dir()
    manifest = read_manifest(root)
    raw = load_user_mesh(path)
    visual, scale = normalise(raw, category)
    method, ratio = choose_method(visual)
    record = {"name": name, "category": category, "split": split, "method": method, "scale": round(scale, 6),
              "mass": _mass(visual, category), "color": list(_color(raw, category)),
              "source": f"import:{path}", "source_sha256": sha256_file(path)}
    entry = _entry_from_record(root, record, visual, root / "cache" / "coacd", force=False)
    imports = read_imports(root)
    replaced = name in imports
    imports.pop(name, None)
    imports[name] = record
    write_imports(root, imports)
    instances = {n: e for n, e in manifest["instances"].items() if n != name}
    instances[name] = entry
    write_manifest(root, instances, make_sets(instances), manifest.get("generator_version", "unknown"))
    ext = ", ".join(f"{v:.3f}" for v in entry["extents"])
    print(f"{'replaced' if replaced else 'imported'} {name} ({category}, split {split}) from {path}: "
          f"scale {scale:.4g}, extents [{ext}] m, mass {entry['mass']:.3f} kg, "
          f"{len(entry['collision'])} convex part(s) ({'CoACD' if method == COACD else 'single hull'}, "
          f"fill ratio {ratio:.2f})")
    warning = grasp_warning(category, entry["extents"])
    if warning:
        print(warning)
