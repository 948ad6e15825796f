"""Convex decomposition: CoACD for concave pieces, a single hull for convex ones, with a cache.

CoACD runs in-process through its Python API. Results are cached under
``<library>/cache/coacd/<key>/`` where ``key`` is the sha256 of the piece's OBJ bytes, the
decomposition parameters and the CoACD version, so a rebuild with unchanged geometry reads
parts from disk instead of recomputing them.
"""

from __future__ import annotations

import json
import os
import shutil
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import trimesh

from ..provenance import atomic_write_text, sha256_bytes
from .meshes import obj_text, quantize, read_obj, reduced_hull
from .shape import COACD, HULL


@dataclass(frozen=True)
class CoacdParams:
    """The CoACD settings that affect its output (all part of the cache key)."""

    threshold: float = 0.06
    max_convex_hull: int = -1
    preprocess_mode: str = "auto"
    preprocess_resolution: int = 30
    resolution: int = 600
    mcts_nodes: int = 20
    mcts_iterations: int = 40
    mcts_max_depth: int = 3
    merge: bool = True
    seed: int = 0


# Vertices per convex part at most (PhysX cooks at most 255; fewer is faster and byte-stable).
MAX_HULL_VERTICES = 128

# Tuned on 2 cores: about 1-3 s per vessel, cavities stay open (see tests/test_objects.py).
PARAMS: dict[str, CoacdParams] = {
    "bowl": CoacdParams(threshold=0.07, max_convex_hull=32),
    "pan": CoacdParams(threshold=0.06, max_convex_hull=40),
    "household": CoacdParams(threshold=0.06, max_convex_hull=24),
    "import": CoacdParams(threshold=0.06, max_convex_hull=32, preprocess_mode="auto"),
}


def params_for(category: str) -> CoacdParams:
    """The CoACD parameters used for a category's concave pieces."""
    return PARAMS.get(category, PARAMS["import"])


def coacd_version() -> str:
    """The installed CoACD version (part of the cache key)."""
    try:
        from importlib.metadata import version
        return version("coacd")
    except Exception:  # pragma: no cover - metadata missing in odd installs
        return "unknown"


def cache_key(mesh: trimesh.Trimesh, params: CoacdParams) -> str:
    """The cache key of a piece: sha256 of its OBJ bytes, the parameters and the CoACD version."""
    blob = obj_text(quantize(mesh), normals=False).encode("utf-8")
    meta = json.dumps({"params": asdict(params), "coacd": coacd_version(), "max_hull_vertices": MAX_HULL_VERTICES},
                      sort_keys=True).encode("utf-8")
    return sha256_bytes(blob + b"\n" + meta)


def _clean_hull(vertices: np.ndarray) -> trimesh.Trimesh | None:
    """The convex hull of a part's vertices, or None when it is degenerate (flat or tiny)."""
    try:
        part = reduced_hull(vertices, MAX_HULL_VERTICES)
    except Exception:
        return None
    if len(part.faces) < 4 or part.volume < 1e-10:
        return None
    return quantize(part)


def run_coacd(mesh: trimesh.Trimesh, params: CoacdParams) -> list[trimesh.Trimesh]:
    """Decompose ``mesh`` with CoACD; each returned part is a closed convex hull."""
    import coacd
    coacd.set_log_level("error")
    src = quantize(mesh)
    cm = coacd.Mesh(np.asarray(src.vertices, dtype=np.float64), np.asarray(src.faces, dtype=np.int32))
    raw = coacd.run_coacd(cm, **asdict(params))
    parts = [p for p in (_clean_hull(np.asarray(v)) for v, _f in raw) if p is not None]
    if not parts:
        parts = [quantize(reduced_hull(src.vertices, MAX_HULL_VERTICES))]
    return parts


def _read_cached(folder: Path) -> list[trimesh.Trimesh] | None:
    """Parts stored in a cache folder, or None when the folder is absent or incomplete."""
    meta = folder / "meta.json"
    if not meta.is_file():
        return None
    try:
        count = int(json.loads(meta.read_text())["parts"])
        return [read_obj((folder / f"part_{k:03d}.obj").read_text()) for k in range(count)]
    except (OSError, ValueError, KeyError):
        return None


def _write_cache(folder: Path, parts: list[trimesh.Trimesh], params: CoacdParams, seconds: float) -> None:
    """Store parts atomically: write a temp folder, then rename it into place."""
    tmp = folder.parent / f".tmp-{folder.name}-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    for k, part in enumerate(parts):
        atomic_write_text(tmp / f"part_{k:03d}.obj", obj_text(part, normals=False, header="gentp convex part"))
    atomic_write_text(tmp / "meta.json", json.dumps(
        {"parts": len(parts), "params": asdict(params), "coacd": coacd_version(), "seconds": round(seconds, 2)},
        sort_keys=True, indent=2) + "\n")
    shutil.rmtree(folder, ignore_errors=True)
    try:
        os.replace(tmp, folder)
    except OSError:  # another process stored the same key first
        shutil.rmtree(tmp, ignore_errors=True)


def decompose_cached(mesh: trimesh.Trimesh, params: CoacdParams, cache_root: Path,
                     force: bool = False) -> tuple[list[trimesh.Trimesh], bool]:
    """CoACD parts of ``mesh``, from the cache when present; returns (parts, was_cached)."""
    folder = Path(cache_root) / cache_key(mesh, params)
    if not force:
        cached = _read_cached(folder)
        if cached is not None:
            return cached, True
    start = time.perf_counter()
    parts = run_coacd(mesh, params)
    _write_cache(folder, parts, params, time.perf_counter() - start)
    return parts, False


def single_hull(mesh: trimesh.Trimesh) -> list[trimesh.Trimesh]:
    """The one convex part of a convex-ish piece."""
    return [quantize(reduced_hull(mesh.vertices, MAX_HULL_VERTICES))]


def decompose_piece(mesh: trimesh.Trimesh, method: str, params: CoacdParams, cache_root: Path,
                    force: bool = False) -> tuple[list[trimesh.Trimesh], bool | None]:
    """Parts of one piece by its method; the flag is was_cached for CoACD and None for a hull."""
    if method == HULL:
        return single_hull(mesh), None
    if method == COACD:
        return decompose_cached(mesh, params, cache_root, force)
    raise ValueError(f"unknown decomposition method {method!r}")
