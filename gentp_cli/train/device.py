"""Where training runs: CUDA when present (``auto``), else the CPU with a sensible thread count."""

from __future__ import annotations

import os

import torch

from ..errors import UserError


def setup_device(device: str, threads: int) -> torch.device:
    """The torch device for ``device`` (auto, cpu, cuda); sets the CPU thread count (0: ``$GENTP_THREADS``
    if set, else this process's share of the cores, at most 8). In a distributed run rank r gets GPU r."""
    from .distributed import world
    rank, n_proc = world()
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    threads = threads or int(os.environ.get("GENTP_THREADS", "0") or 0)
    n = threads if threads > 0 else max(1, min(8, cores // n_proc))
    torch.set_num_threads(n)
    if device == "cuda" and not torch.cuda.is_available():
        raise UserError("--device cuda was asked for but no CUDA device is available; use --device auto or cpu")
    if device == "cuda" or (device == "auto" and torch.cuda.is_available()):
        return torch.device("cuda", rank) if n_proc > 1 else torch.device("cuda")
    return torch.device("cpu")
