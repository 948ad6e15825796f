"""Data-parallel training on several devices with PyTorch's DistributedDataParallel.

``gentp train ... --devices N`` spawns N processes (or joins the ones ``torchrun`` started: it
reads RANK / WORLD_SIZE); each takes every N-th item of every batch, DDP averages the gradients,
so a step sees the same batch as a single-process run. Rank 0 alone validates, writes the
checkpoint and the recording; the checkpoint is the plain model's state dict, loadable exactly
like a single-device one. Backend: nccl on CUDA (one GPU per rank), gloo on the CPU.
"""

from __future__ import annotations

import os
import socket
import sys
import tempfile
from pathlib import Path
from typing import Any, Callable

import torch
import torch.distributed as dist
from torch import nn

from ..errors import UserError


def world() -> tuple[int, int]:
    """(rank, world size) of this process; (0, 1) outside a distributed run."""
    if dist.is_available() and dist.is_initialized():
        return dist.get_rank(), dist.get_world_size()
    return 0, 1


def is_main() -> bool:
    """True on rank 0 (or when not distributed): the process that writes files."""
    return world()[0] == 0


def barrier() -> None:
    """Wait for every rank (no-op outside a distributed run)."""
    if world()[1] > 1:
        dist.barrier()


def local_items(idx: torch.Tensor) -> torch.Tensor:
    """This rank's share (every world-th item) of a batch's item indices."""
    rank, n = world()
    return idx[rank::n] if n > 1 else idx


class StepModule(nn.Module):
    """Wraps a model and its loss function so DDP sees one ``forward(idx) -> losses``."""

    def __init__(self, model: nn.Module, step: Callable[[torch.Tensor], dict[str, torch.Tensor]]):
        super().__init__()
        self.model = model
        self._step = step

    def forward(self, idx: torch.Tensor) -> dict[str, torch.Tensor]:
        return self._step(idx)


def wrap_step(model: nn.Module, step: Callable) -> Callable[[torch.Tensor], dict[str, torch.Tensor]]:
    """``step`` itself on one process; the DDP-wrapped step (gradients averaged) on several."""
    if world()[1] == 1:
        return step
    from torch.nn.parallel import DistributedDataParallel as DDP
    dev = next(model.parameters()).device
    ddp = DDP(StepModule(model, step), device_ids=[dev.index] if dev.type == "cuda" else None,
              find_unused_parameters=True)
    return ddp


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _init(rank: int, n: int, device: str) -> None:
    use_cuda = device != "cpu" and torch.cuda.is_available()
    if use_cuda:
        if torch.cuda.device_count() < n:
            raise UserError(f"--devices {n} asks for {n} GPUs but {torch.cuda.device_count()} are visible")
        torch.cuda.set_device(rank)
    dist.init_process_group("nccl" if use_cuda else "gloo", rank=rank, world_size=n)


def _worker(rank: int, fn: Callable, args: tuple, n: int, device: str, err_file: str) -> None:
    os.environ.update({"RANK": str(rank), "WORLD_SIZE": str(n), "LOCAL_RANK": str(rank)})
    try:
        _init(rank, n, device)
        fn(*args)
    except UserError as e:
        if rank == 0:
            Path(err_file).write_text(str(e))
        sys.exit(2)
    finally:
        if dist.is_initialized():
            dist.destroy_process_group()


def launch(fn: Callable[..., Any], args: tuple, devices: int, device: str = "auto") -> Any:
    """Run ``fn(*args)`` on ``devices`` processes (spawned here, or this one when torchrun started
    it); a UserError in rank 0 comes back as a UserError here."""
    if devices < 1:
        raise UserError(f"--devices must be at least 1 (got {devices})")
    if "RANK" in os.environ and "WORLD_SIZE" in os.environ and int(os.environ["WORLD_SIZE"]) > 1:
        if not dist.is_initialized():                                   # started by torchrun
            _init(int(os.environ.get("LOCAL_RANK", os.environ["RANK"])), int(os.environ["WORLD_SIZE"]), device)
        return fn(*args)
    if devices == 1:
        return fn(*args)
    os.environ.setdefault("MASTER_ADDR", "127.0.0.1")
    os.environ["MASTER_PORT"] = str(_free_port())
    import torch.multiprocessing as mp
    with tempfile.TemporaryDirectory() as tmp:
        err = Path(tmp) / "error.txt"
        try:
            mp.spawn(_worker, args=(fn, args, devices, device, str(err)), nprocs=devices, join=True)
        except mp.ProcessExitedException:
            if err.is_file():
                raise UserError(err.read_text()) from None
            raise
    return None
