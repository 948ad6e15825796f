"""The epoch loop shared by both training commands: seeded data order, progress bar, validation,
best-on-validation, and the resume point after every epoch.

Data order of epoch e is a permutation drawn from its own generator seeded by (seed, e), and
the global torch RNG state is saved with the resume point, so ``--resume`` after a kill reaches
the same parameters as an uninterrupted run with the same seed.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import torch
from tqdm import tqdm

from ..errors import UserError
from ..progress import bar as progress_bar
from ..provenance import ensure_dir, write_json
from .checkpoint import METRICS, MODEL, load_last, save_last, save_model, write_final
from .distributed import barrier, is_main, local_items, world, wrap_step


@dataclass
class Fit:
    """What a training command hands to :func:`fit`."""

    out: Path
    model: torch.nn.Module
    opt: torch.optim.Optimizer
    epochs: int
    n_items: int
    batch_size: int
    seed: int
    step: Callable[[torch.Tensor], dict[str, torch.Tensor]]   # item indices -> losses ("loss" is optimised)
    evaluate: Callable[[int], tuple[dict[str, Any], float]]   # epoch -> (metrics, score; higher is better)
    config: dict[str, Any]
    resume: bool = False
    recorder: Any = None                                      # viz.train_log.TrainRecorder or None
    desc: str = "train"
    grad_clip: float = 0.0                                    # total gradient norm clipped to (0: off)


def epoch_order(n: int, seed: int, epoch: int) -> torch.Tensor:
    """The item order of ``epoch``: depends only on (seed, epoch, n)."""
    return torch.randperm(n, generator=torch.Generator().manual_seed(seed * 100_003 + epoch))


def prepare_out(out: Path, resume: bool) -> bool:
    """Create ``out``; True when there is a resume point to continue. UserError for a finished or
    started run without --resume."""
    out = Path(out)
    has_last = (out / "last" / MODEL).is_file()
    if has_last and not resume:
        raise UserError(f"{out} already holds a training run; continue it with --resume or choose another --out")
    ensure_dir(out)
    return has_last and resume


def fit(f: Fit) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Train for ``f.epochs`` epochs (continuing the resume point when asked); returns the best
    epoch's metrics and the per-epoch history. Writes best/, last/ and the final files."""
    start, history, best = 0, [], -float("inf")
    if prepare_out(f.out, f.resume):
        start, history, best = load_last(f.out, f.model, f.opt, f.config)
    best_metrics = next((h for h in history if h.get("best")), {})
    stepper = wrap_step(f.model, f.step)
    for epoch in range(start, f.epochs):
        t0 = time.perf_counter()
        losses = _train_epoch(f, epoch, stepper)
        if not is_main():                 # rank 0 validates and writes; the others wait for it
            barrier()
            continue
        metrics, score = f.evaluate(epoch)
        row = {"epoch": epoch + 1, "wall_s": time.perf_counter() - t0, **losses, **metrics}
        if score > best:
            best, best_metrics = score, row
            for h in history:
                h["best"] = False
            row["best"] = True
            save_model(Path(f.out) / "best" / MODEL, f.model)
            write_json(Path(f.out) / "best" / METRICS, row)
        history.append(row)
        if f.recorder is not None:
            f.recorder.epoch(epoch + 1, row)
        save_last(f.out, f.model, f.opt, epoch + 1, history, best, f.config)
        tqdm.write(f"{f.desc} epoch {epoch + 1}/{f.epochs}: " + json.dumps(_short(row)))
        barrier()
    metrics = {"best": best_metrics, "history": history, "epochs": f.epochs, "devices": world()[1]}
    if is_main():
        write_final(f.out, f.config, metrics, f.seed)
    return best_metrics, history


def _train_epoch(f: Fit, epoch: int, stepper: Callable[[torch.Tensor], dict[str, torch.Tensor]]) -> dict[str, float]:
    """One pass in the epoch's order; with several processes each takes its share of every batch
    (a last batch smaller than the process count is skipped so all ranks step together)."""
    f.model.train()
    order = epoch_order(f.n_items, f.seed, epoch)
    sums: dict[str, float] = {}
    n, peak = 0, 0.0
    bar = progress_bar(range(0, f.n_items, f.batch_size), desc=f"{f.desc} {epoch + 1}/{f.epochs}", unit="batch",
                       leave=False, dynamic_ncols=True, disable=not is_main())
    for i in bar:
        idx = order[i:i + f.batch_size]
        if len(idx) < world()[1]:
            continue
        losses = stepper(local_items(idx))
        f.opt.zero_grad(set_to_none=True)
        losses["loss"].backward()
        norm = clip_gradients(f.model, f.grad_clip)
        f.opt.step()
        n += 1
        for k, v in losses.items():
            sums[k] = sums.get(k, 0.0) + float(v.detach())
        sums["grad_norm"] = sums.get("grad_norm", 0.0) + norm
        peak = max(peak, norm)
        bar.set_postfix(loss=f"{sums['loss'] / n:.4f}", refresh=False)
        if f.recorder is not None:
            f.recorder.losses(epoch * 100_000 + i // f.batch_size, {k: float(v.detach()) for k, v in losses.items()})
    return {**{f"train/{k}": v / max(n, 1) for k, v in sums.items()}, "train/grad_norm_max": peak}


def clip_gradients(model: torch.nn.Module, max_norm: float) -> float:
    """The total L2 norm of ``model``'s gradients before clipping; scaled down to ``max_norm``
    when it is larger (``max_norm`` 0: left as they are)."""
    params = [p for p in model.parameters() if p.grad is not None]
    if not params:
        return 0.0
    norm = torch.nn.utils.get_total_norm([p.grad for p in params])
    if max_norm > 0:
        torch.nn.utils.clip_grads_with_norm_(params, max_norm, norm)
    return float(norm)


def _short(row: dict[str, Any]) -> dict[str, Any]:
    shown = ("train/loss", "train/grad_norm_max", "seen/acc", "seen/f1", "seen/mask_iou", "unseen/acc", "unseen/mask_iou")
    keep = [k for k in row if "/" not in k or k in shown]
    return {k: round(row[k], 4) if isinstance(row[k], float) else row[k] for k in keep}
