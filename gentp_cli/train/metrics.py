"""Validation metrics: per-predicate accuracy, F1 and confusion; mask IoU."""

from __future__ import annotations

import numpy as np
import torch

from ..symbols import BINARY, UNARY
from .losses import pair_mask


class PredicateCounter:
    """Accumulates the 2x2 confusion (tn, fp, fn, tp) of every predicate over labelled entries."""

    def __init__(self) -> None:
        self.names = UNARY + BINARY
        self.conf = np.zeros((len(self.names), 2, 2), np.int64)      # [pred, truth, predicted]

    def update(self, unary: torch.Tensor, binary: torch.Tensor, batch: dict[str, torch.Tensor]) -> None:
        """unary (B,K,U), binary (B,K,K,Bn) logits against the labels of ``batch``."""
        valid = batch["valid"]
        for p in range(unary.shape[-1]):
            self._add(p, unary[..., p], batch["unary"][..., p], valid)
        pairs = pair_mask(valid)
        for p in range(binary.shape[-1]):
            self._add(len(UNARY) + p, binary[..., p], batch["binary"][..., p], pairs)

    def _add(self, p: int, logits: torch.Tensor, labels: torch.Tensor, keep: torch.Tensor) -> None:
        keep = keep & (labels >= 0)
        t = labels[keep].long().cpu().numpy()
        y = (logits[keep] > 0).long().cpu().numpy()
        np.add.at(self.conf[p], (t, y), 1)

    def summary(self) -> dict[str, float]:
        """acc, f1 (means over predicates with labels) and acc/<P>, f1/<P> per predicate."""
        out: dict[str, float] = {}
        accs, f1s = [], []
        for p, name in enumerate(self.names):
            c = self.conf[p]
            n = c.sum()
            if n == 0:
                continue
            tp, fp, fn = c[1, 1], c[0, 1], c[1, 0]
            acc = float((c[0, 0] + tp) / n)
            f1 = float(2 * tp / (2 * tp + fp + fn)) if tp + fp + fn else 1.0
            out[f"acc/{name}"], out[f"f1/{name}"] = acc, f1
            accs.append(acc)
            f1s.append(f1)
        total = self.conf.sum()
        out["acc"] = float(np.mean(accs)) if accs else float("nan")
        out["acc_all"] = float(self.conf[:, [0, 1], [0, 1]].sum() / total) if total else float("nan")
        out["f1"] = float(np.mean(f1s)) if f1s else float("nan")
        return out


class ChangeMeter:
    """Accuracy on the atoms whose true value changes between two states (the skill's effect).

    Atoms that stay the same dominate plain accuracy, so a model that predicts "nothing changes"
    scores high there and exactly 0 here."""

    def __init__(self) -> None:
        self.correct, self.total = 0, 0

    def update(self, unary: torch.Tensor, binary: torch.Tensor, before: dict[str, torch.Tensor],
               after: dict[str, torch.Tensor]) -> None:
        """unary (B,K,U), binary (B,K,K,Bn) predicted logits for ``after``; labels of both states."""
        valid = before["valid"] & after["valid"]
        pairs = pair_mask(valid)
        for logits, a, b, keep in ((unary, before["unary"], after["unary"], valid.unsqueeze(-1)),
                                   (binary, before["binary"], after["binary"], pairs.unsqueeze(-1))):
            changed = keep & (a >= 0) & (b >= 0) & (a != b)
            self.correct += int(((logits > 0).long() == b.long())[changed].sum())
            self.total += int(changed.sum())

    def value(self) -> float:
        return self.correct / self.total if self.total else float("nan")


class IoUMeter:
    """Mean IoU of predicted (logit > 0) and true (soft mask >= 0.5) masks over valid slots with a
    non-empty union."""

    def __init__(self) -> None:
        self.total, self.n = 0.0, 0

    def update(self, logits: torch.Tensor, target: torch.Tensor, valid: torch.Tensor) -> None:
        """logits, target (B, K, S, S); valid (B, K)."""
        pred, true = logits > 0, target >= 0.5
        inter = (pred & true).sum((-1, -2)).float()
        union = (pred | true).sum((-1, -2)).float()
        keep = valid & (union > 0)
        self.total += float((inter[keep] / union[keep]).sum())
        self.n += int(keep.sum())

    def value(self) -> float:
        return self.total / self.n if self.n else float("nan")
