"""Running the CoACD decompositions a build is missing, with a progress bar, on 1-2 processes.

Results go straight into the cache; the build then reads every instance's parts from it.
"""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from .decompose import CoacdParams, decompose_cached


@dataclass(frozen=True)
class CoacdJob:
    """One piece to decompose: a label for messages, the (quantised) mesh and its parameters."""

    label: str
    mesh: trimesh.Trimesh
    params: CoacdParams


def _run_one(vertices: np.ndarray, faces: np.ndarray, params: CoacdParams, cache_root: str) -> int:
    """Worker entry point: decompose one piece into the cache; returns its number of parts."""
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    parts, _cached = decompose_cached(mesh, params, Path(cache_root), force=True)
    return len(parts)


def default_workers(n_jobs: int) -> int:
    """Processes to use: at most 2 (the build machines are small and shared), at most one per job."""
    return max(1, min(2, os.cpu_count() or 1, n_jobs))


def run_jobs(jobs: list[CoacdJob], cache_root: Path, progress: bool = True, workers: int | None = None) -> None:
    """Compute every job into the cache, showing a tqdm bar when ``progress`` and there is work."""
    if not jobs:
        return
    from ..progress import bar as progress_bar
    workers = workers or default_workers(len(jobs))
    bar = progress_bar(total=len(jobs), desc="CoACD convex decomposition", unit="mesh", disable=not progress)
    try:
        if workers <= 1:
            for job in jobs:
                bar.set_postfix_str(job.label, refresh=False)
                _run_one(np.asarray(job.mesh.vertices), np.asarray(job.mesh.faces), job.params, str(cache_root))
                bar.update(1)
            return
        ctx = multiprocessing.get_context("fork")
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
            futures = {pool.submit(_run_one, np.asarray(j.mesh.vertices), np.asarray(j.mesh.faces), j.params,
                                   str(cache_root)): j.label for j in jobs}
            for fut in as_completed(futures):
                fut.result()
                bar.set_postfix_str(futures[fut], refresh=False)
                bar.update(1)
    finally:
        bar.close()
