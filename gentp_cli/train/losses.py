"""Losses: predicate cross-entropy over labelled slots and pairs (and over changed atoms), class-balanced mask
BCE, L_reg."""

from __future__ import annotations

import torch
import torch.nn.functional as F


def pair_mask(valid: torch.Tensor) -> torch.Tensor:
    """(B, K) valid slots -> (B, K, K) valid ordered pairs (i != j)."""
    K = valid.shape[1]
    eye = torch.eye(K, dtype=torch.bool, device=valid.device)
    return valid.unsqueeze(2) & valid.unsqueeze(1) & ~eye


def _mean_bce(logits: torch.Tensor, labels: torch.Tensor, keep: torch.Tensor) -> torch.Tensor:
    """Mean BCE per predicate (last axis) over kept entries, averaged over predicates that have any."""
    keep = keep & (labels >= 0)
    bce = F.binary_cross_entropy_with_logits(logits, labels.clamp(min=0).float(), reduction="none") * keep
    n = keep.sum(dim=tuple(range(keep.dim() - 1))).float()
    per = bce.sum(dim=tuple(range(bce.dim() - 1))) / n.clamp(min=1)
    return per[n > 0].mean() if (n > 0).any() else logits.sum() * 0


def symbol_loss(unary: torch.Tensor, binary: torch.Tensor, batch: dict[str, torch.Tensor]) -> torch.Tensor:
    """Predicate cross-entropy: unary (B,K,U), binary (B,K,K,Bn) logits against the batch's labels."""
    valid = batch["valid"]
    lu = _mean_bce(unary, batch["unary"], valid.unsqueeze(-1).expand_as(unary))
    lb = _mean_bce(binary, batch["binary"], pair_mask(valid).unsqueeze(-1).expand_as(binary))
    return lu + lb


def change_loss(unary: torch.Tensor, binary: torch.Tensor, prev: dict[str, torch.Tensor],
                nxt: dict[str, torch.Tensor], false_changes: float = 0.0) -> torch.Tensor:
    """BCE of the predicted next state on the atoms whose label the step changes (both labelled),
    and, weighing ``false_changes`` each against their 1, on those the prediction changes and the
    step did not.

    unary (B,K,U), binary (B,K,K,Bn) logits; ``prev`` / ``nxt``: the step's two frame batches.
    Random exploration changes a few atoms per step among hundreds, so the plain alignment is
    minimised by predicting "nothing changes"; this term weighs every changed atom equally and
    is 0 for a batch without any change (or predicted change)."""
    valid = prev["valid"] & nxt["valid"]

    def weights(logits: torch.Tensor, a: torch.Tensor, b: torch.Tensor, slots: torch.Tensor) -> torch.Tensor:
        known = slots & (a >= 0) & (b >= 0)
        w = (known & (a != b)).float()
        if false_changes > 0:
            wrong = known & (a == b) & ((logits.detach() > 0).to(a.dtype) != a)
            w = w + false_changes * wrong.float()
        return w

    wu = weights(unary, prev["unary"], nxt["unary"], valid.unsqueeze(-1))
    wb = weights(binary, prev["binary"], nxt["binary"], pair_mask(valid).unsqueeze(-1))
    keep_u, keep_b = wu > 0, wb > 0
    logits = torch.cat([unary[keep_u], binary[keep_b]])
    labels = torch.cat([nxt["unary"][keep_u], nxt["binary"][keep_b]]).float()
    if len(logits) == 0:
        return unary.sum() * 0
    w = torch.cat([wu[keep_u], wb[keep_b]])
    return (F.binary_cross_entropy_with_logits(logits, labels, reduction="none") * w).sum() / w.sum()


def seg_loss(logits: torch.Tensor, target: torch.Tensor, valid: torch.Tensor) -> torch.Tensor:
    """Class-balanced mask BCE: logits and soft targets (B, K, S, S), valid (B, K); foreground and
    background pixels each weigh one half, whatever their counts."""
    w = valid[..., None, None].float()
    pos, neg = (target * w).sum(), ((1 - target) * w).sum()
    lp = (F.softplus(-logits) * target * w).sum() / pos.clamp(min=1)
    ln = (F.softplus(logits) * (1 - target) * w).sum() / neg.clamp(min=1)
    return 0.5 * (lp + ln)


def reg_loss(pred: torch.Tensor, target: torch.Tensor, valid: torch.Tensor) -> torch.Tensor:
    """L_reg: mean squared L2 distance over valid slots, pred and target (B, K, D)."""
    d = ((pred - target) ** 2).sum(-1) * valid
    return d.sum() / valid.sum().clamp(min=1)
