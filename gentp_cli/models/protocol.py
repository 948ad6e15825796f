"""What the planner needs from a learned transition model; Ours and DAF both satisfy it."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import torch


@runtime_checkable
class TransitionModel(Protocol):
    """``param_kind`` says what ``param`` is: ``"pixel"`` (B, 2) (row, col) of the 128x128 frame
    (Ours), or ``"vector"`` (B, 3) the 3D skill point (DAF)."""

    param_kind: str

    def encode(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        """batch (rgb (B,3,S,S), masks (B,K,S,S), valid (B,K)) -> x (B, K, D)."""
        ...

    def decode_symbols(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """x (B, K, D) -> unary (B, K, U), binary (B, K, K, Bn) logits."""
        ...

    def transition(self, x: torch.Tensor, skill: torch.Tensor, target_index: torch.Tensor, param: torch.Tensor,
                   valid: torch.Tensor | None = None) -> torch.Tensor:
        """x (B, K, D), skill (B,), target_index (B,), param -> x_next (B, K, D)."""
        ...
