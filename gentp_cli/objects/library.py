"""Building the object library: generate every instance, decompose, write files and the manifest.

``run_assets_build`` is the ``gentp assets build`` command; ``run_assets_import`` (in
:mod:`.importer`) is ``gentp assets import``. The loader API (:func:`load_library`) is
re-exported here for convenience.
"""

from __future__ import annotations

import os
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import trimesh

from ..paths import assets_dir
from .catalog import CATEGORIES, SPLITS, Spec, catalog, mass_for
from .colors import pick_color
from .decompose import cache_key, decompose_piece, params_for
from .generators import GENERATOR_VERSION, color_rng, generate
from .importer import rebuild_imports, run_assets_import
from .jobs import CoacdJob, run_jobs
from .manifest import Instance, Library, load_library
from .meshes import bottom_centre_offset, quantize
from .shape import COACD, Shape
from .store import make_entry, make_sets, remove_stale_objects, write_instance_files, write_manifest

__all__ = ["BuildReport", "build_library", "run_assets_build", "run_assets_import", "load_library",
           "Instance", "Library", "CATEGORIES"]


@dataclass
class BuildReport:
    """What a build did: counts, cache use, convex parts per concave instance, wall time."""

    root: Path
    counts: Counter = field(default_factory=Counter)          # (category, split) -> instances
    coacd_cached: int = 0
    coacd_computed: int = 0
    hulls: int = 0
    parts: dict[str, int] = field(default_factory=dict)       # concave instance -> convex parts
    imported: int = 0
    removed: list[str] = field(default_factory=list)
    seconds: float = 0.0


def cache_dir(root: Path) -> Path:
    """Where CoACD results are cached inside a library folder."""
    return Path(root) / "cache" / "coacd"


def placed_shape(spec: Spec) -> Shape:
    """The spec's shape, moved so its bounding-box bottom centre is the origin, vertices quantised."""
    shape = generate(spec.kind, spec.seed)
    shape = shape.translated(bottom_centre_offset(shape.visual.bounds))
    return Shape(quantize(shape.visual), shape.pieces, shape.grasp_point)


def _missing_jobs(shapes: dict[str, tuple[Spec, Shape]], cache: Path, force: bool) -> list[CoacdJob]:
    """CoACD jobs whose result is not in the cache yet (all of them with ``force``)."""
    jobs = []
    for name, (spec, shape) in shapes.items():
        params = params_for(spec.category)
        for k, piece in enumerate(shape.pieces):
            if piece.method != COACD:
                continue
            key = cache_key(piece.mesh, params)
            if force or not (cache / key / "meta.json").is_file():
                jobs.append(CoacdJob(f"{name}#{k}", quantize(piece.mesh), params))
    return jobs


def _assemble(spec: Spec, shape: Shape, root: Path, report: BuildReport) -> dict[str, Any]:
    """Collision parts (from the now-warm cache) and files for one instance; its manifest entry."""
    params = params_for(spec.category)
    parts: list[trimesh.Trimesh] = []
    for piece in shape.pieces:
        got, cached = decompose_piece(piece.mesh, piece.method, params, cache_dir(root))
        parts += got
        report.hulls += cached is None
    if shape.concave:
        report.parts[spec.name] = len(parts)
    visual, collision, sha = write_instance_files(root, spec.name, shape.visual, parts)
    return make_entry(name=spec.name, category=spec.category, split=spec.split, kind=spec.kind,
                      visual_mesh=shape.visual, mass=mass_for(spec.category, spec.kind, shape.visual.volume),
                      color=pick_color(spec.kind, spec.index, color_rng(spec.seed)), visual=visual,
                      collision=collision,
                      concave=shape.concave, source=spec.source, sha256=sha, grasp_point=shape.grasp_point)


def build_library(root: Path | None = None, force: bool = False, progress: bool = True,
                  workers: int | None = None) -> BuildReport:
    """Build (or refresh) the library at ``root``; cached CoACD results are reused unless ``force``."""
    start = time.perf_counter()
    root = Path(root) if root is not None else assets_dir()
    root.mkdir(parents=True, exist_ok=True)
    report = BuildReport(root=root)
    shapes = {spec.name: (spec, placed_shape(spec)) for spec in catalog()}
    n_coacd = sum(p.method == COACD for _s, sh in shapes.values() for p in sh.pieces)
    missing = _missing_jobs(shapes, cache_dir(root), force)
    run_jobs(missing, cache_dir(root), progress=progress, workers=workers)
    report.coacd_computed, report.coacd_cached = len(missing), n_coacd - len(missing)
    instances = {name: _assemble(spec, shape, root, report) for name, (spec, shape) in shapes.items()}
    imported = rebuild_imports(root, set(instances), cache_dir(root), force)
    report.imported = len(imported)
    instances.update(imported)
    for entry in instances.values():
        report.counts[(entry["category"], entry["split"])] += 1
    report.removed = remove_stale_objects(root, instances)
    write_manifest(root, instances, make_sets(instances), GENERATOR_VERSION)
    report.seconds = time.perf_counter() - start
    return report


def _parts_summary(report: BuildReport) -> str:
    """'bowl 8-14, household 5-12, ...': convex parts per concave instance, by name prefix."""
    by_cat: dict[str, list[int]] = {}
    for name, n in report.parts.items():
        by_cat.setdefault(name.split("_")[0], []).append(n)
    return ", ".join(f"{c} {min(v)}-{max(v)}" for c, v in sorted(by_cat.items())) or "none"


def format_report(report: BuildReport) -> str:
    """A short human summary of a build."""
    lines = [f"object library: {report.root}"]
    for cat in CATEGORIES:
        per = {s: report.counts[(cat, s)] for s in SPLITS if report.counts[(cat, s)]}
        total = sum(per.values())
        lines.append(f"  {cat:<10s}{total:3d}  (" + ", ".join(f"{s} {n}" for s, n in per.items()) + ")")
    if report.imported:
        lines.append(f"  imported instances kept: {report.imported}")
    lines.append(f"  CoACD decompositions: {report.coacd_computed} computed, {report.coacd_cached} cached; "
                 f"{report.hulls} single convex hulls")
    lines.append(f"  convex parts per concave instance: {_parts_summary(report)}")
    if report.removed:
        lines.append(f"  removed stale objects: {', '.join(report.removed)}")
    lines.append(f"  built in {report.seconds:.1f} s")
    return "\n".join(lines)


def run_assets_build(out: Path | None = None, force: bool = False) -> None:
    """``gentp assets build``: build the library into ``out`` (default: assets dir) and print a summary."""
    workers = int(os.environ.get("GENTP_BUILD_WORKERS", "0")) or None
    report = build_library(out, force=force, progress=True, workers=workers)
    print(format_report(report))
