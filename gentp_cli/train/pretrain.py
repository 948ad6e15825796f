"""``gentp train pretrain``: the hybrid representation (f_enc, f_syb, f_seg; Sec. III-B).

Objective: predicate cross-entropy + ``seg_weight`` x class-balanced mask reconstruction
(``--no-seg``: the symbol-only representation). Validation: per-predicate accuracy and F1 and
mask IoU on the dataset's val split (Seen) and, with ``--unseen``, on a held-out dataset of
Unseen instances. The best epoch (by Seen accuracy + IoU) is kept.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from ..models.representation import Representation
from .checkpoint import data_ref, vocabulary
from .config import ModelConfig, PretrainConfig
from .device import setup_device
from .distributed import is_main
from .frames import FrameSet, load_frames, open_checked
from .losses import seg_loss, symbol_loss
from .loop import Fit, fit
from .metrics import IoUMeter, PredicateCounter


@dataclass(frozen=True)
class PretrainRun:
    """Where the data is and where the run goes."""

    data: Path
    out: Path
    unseen: Path | None = None
    preset: str = "debug"
    resume: bool = False


def representation_loss(rep: Representation, batch: dict[str, torch.Tensor], seg_weight: float,
                        x: torch.Tensor | None = None) -> dict[str, torch.Tensor]:
    """Symbol (+ segmentation) losses of ``rep`` on a frame batch (x: precomputed embeddings)."""
    x = rep.encode(batch) if x is None else x
    unary, binary = rep.decode_symbols(x)
    out = {"syb": symbol_loss(unary, binary, batch)}
    if rep.seg is not None:
        out["seg"] = seg_loss(rep.decode_mask(x, batch["valid"]), batch["masks"], batch["valid"])
    out["loss"] = out["syb"] + seg_weight * out.get("seg", 0.0)
    return out


@torch.no_grad()
def evaluate_frames(rep: Representation, frames: FrameSet, device, batch_size: int = 32) -> tuple[dict[str, float],
                                                                                                   PredicateCounter]:
    """Predicate accuracy/F1 (and mask IoU with f_seg) of ``rep`` on every frame."""
    rep.eval()
    counter, iou = PredicateCounter(), IoUMeter()
    for i in range(0, len(frames), batch_size):
        b = frames.batch(torch.arange(i, min(i + batch_size, len(frames))), device)
        x = rep.encode(b)
        counter.update(*rep.decode_symbols(x), b)
        if rep.seg is not None:
            iou.update(rep.decode_mask(x, b["valid"]), b["masks"], b["valid"])
    out = counter.summary()
    out["mask_iou"] = iou.value()
    return out, counter


def run_pretrain(model_cfg: ModelConfig, cfg: PretrainConfig, run: PretrainRun) -> dict[str, Any]:
    """Train and validate the representation; writes the checkpoint folder ``run.out``. Returns the
    best epoch's metrics."""
    cfg.validate()
    model_cfg.validate()
    device = setup_device(cfg.device, cfg.threads)
    ds = open_checked(run.data, "pretrain")
    unseen_ds = open_checked(run.unseen, "pretrain") if run.unseen else None
    s, K = model_cfg.input_size, model_cfg.max_objects
    train = load_frames(ds, ("train",), s, K, cfg.max_frames)
    val = load_frames(ds, ("val",), s, K) if ds.records("val") else train
    unseen = load_frames(unseen_ds, tuple(unseen_ds.splits), s, K) if unseen_ds else None
    torch.manual_seed(cfg.seed)
    rep = Representation(model_cfg).to(device)
    opt = torch.optim.Adam(rep.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    config = {"kind": "representation", "method": "hybrid" if model_cfg.seg else "no-seg", "preset": run.preset,
              "model": model_cfg.to_dict(), "train": cfg.to_dict(), "vocabulary": vocabulary(),
              "data": data_ref(run.data), "unseen": data_ref(run.unseen) if run.unseen else None}
    recorder = _recorder(cfg.record and is_main(), run.out)

    def step(idx: torch.Tensor) -> dict[str, torch.Tensor]:
        return representation_loss(rep, train.batch(idx, device), cfg.seg_weight)

    def evaluate(epoch: int) -> tuple[dict[str, Any], float]:
        seen, counter = evaluate_frames(rep, val, device)
        metrics = {f"seen/{k}": v for k, v in seen.items()}
        if unseen is not None:
            metrics.update({f"unseen/{k}": v for k, v in evaluate_frames(rep, unseen, device)[0].items()})
        if recorder is not None:
            _log_samples(recorder, rep, val, counter, epoch + 1, device)
        score = seen["acc"] + (seen["mask_iou"] if np.isfinite(seen["mask_iou"]) else 0.0)
        return metrics, score

    try:
        best, _ = fit(Fit(Path(run.out), rep, opt, cfg.epochs, len(train), cfg.batch_size, cfg.seed, step, evaluate,
                          config, run.resume, recorder, "pretrain", cfg.grad_clip))
    finally:
        if recorder is not None:
            recorder.close()
    return best


def _recorder(record: bool, out: Path):
    if not record:
        return None
    from ..viz.train_log import TrainRecorder
    return TrainRecorder(Path(out) / "train.rrd")


@torch.no_grad()
def _log_samples(recorder, rep: Representation, frames: FrameSet, counter: PredicateCounter, epoch: int,
                 device) -> None:
    recorder.confusion(epoch, counter.names, counter.conf)
    if rep.seg is None:
        return
    b = frames.batch(torch.arange(min(2, len(frames))), device)
    pred = torch.sigmoid(rep.decode_mask(rep.encode(b)))
    keep = b["valid"]
    recorder.masks(epoch, b["masks"][keep][:8].cpu().numpy(), pred[keep][:8].cpu().numpy(),
                   (b["rgb"][0].permute(1, 2, 0).cpu().numpy() * 255).astype(np.uint8))
