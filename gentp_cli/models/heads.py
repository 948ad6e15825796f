"""Decoders from object embeddings: f_syb (one MLP per predicate) and f_seg (deconv to a mask).

Shapes: ``x`` (B, K, D). Unary heads read x_i, binary heads read [x_i, x_j] for every ordered
pair (the diagonal i == j is computed but carries no label; callers mask it).
"""

from __future__ import annotations

import torch
from torch import nn


def mlp(inp: int, hidden: int, out: int, layers: int = 2) -> nn.Sequential:
    """``layers`` hidden ReLU layers of ``hidden`` units, then a linear output."""
    mods: list[nn.Module] = []
    a = inp
    for _ in range(layers):
        mods += [nn.Linear(a, hidden), nn.ReLU(inplace=True)]
        a = hidden
    mods.append(nn.Linear(a, out))
    return nn.Sequential(*mods)


class SymbolHeads(nn.Module):
    """f_syb: one head per unary predicate on x_i and one per binary predicate on [x_i, x_j]."""

    def __init__(self, dim: int, hidden: int, n_unary: int, n_binary: int):
        super().__init__()
        self.unary = nn.ModuleList(mlp(dim, hidden, 1) for _ in range(n_unary))
        self.binary = nn.ModuleList(mlp(2 * dim, hidden, 1) for _ in range(n_binary))

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """x (B, K, D) -> unary logits (B, K, U), binary logits (B, K, K, Bn) ([b, i, j] = P(x_i, x_j))."""
        return self._unary(x), torch.cat([pair_head(h, x) for h in self.binary], dim=-1)

    def _unary(self, xs: torch.Tensor) -> torch.Tensor:
        """xs (..., D) -> the unary logits (..., U)."""
        return torch.cat([h(xs) for h in self.unary], dim=-1)

    def at(self, x: torch.Tensor, slots: torch.Tensor, left: torch.Tensor,
           right: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """x (B, K, D), T slots (T,) and Q ordered pairs (left (Q,), right (Q,) slot indices) -> the
        unary logits (B, T, U) of those slots and the binary logits (B, Q, Bn) of those pairs only,
        as :meth:`forward` gives them at [b, slots[t]] and [b, left[q], right[q]]."""
        binary = torch.cat([pair_head(h, x, left, right) for h in self.binary], dim=-1)
        return self.unary_at(x, slots), binary

    def unary_at(self, x: torch.Tensor, slots: torch.Tensor) -> torch.Tensor:
        """x (B, K, D) and T slots (T,) -> the unary logits (B, T, U) of those slots."""
        return self._unary(x[:, slots])

    def unary_rows(self, x: torch.Tensor, rows: torch.Tensor, slots: torch.Tensor) -> torch.Tensor:
        """x (B, K, D) and R (row, slot) pairs, (R,) each -> the unary logits (R, U) of those slots
        only, as :meth:`forward` gives them at [rows[r], slots[r]]."""
        return self._unary(x[rows, slots])

    def pairs_at(self, x: torch.Tensor, rows: torch.Tensor, left: torch.Tensor, right: torch.Tensor) -> torch.Tensor:
        """x (B, K, D) and R (row, left slot, right slot) triples, (R,) each -> the binary logits (R, Bn)
        of those pairs only, as :meth:`forward` gives them at [rows[r], left[r], right[r]]."""
        return torch.cat([pair_rows(h, x, rows, left, right) for h in self.binary], dim=-1)


def pair_rows(head: nn.Sequential, x: torch.Tensor, rows: torch.Tensor, left: torch.Tensor,
              right: torch.Tensor) -> torch.Tensor:
    """``head([x_i, x_j])`` at R (row, i, j) triples of x (B, K, D) -> (R, out), with the first layer
    split as in :func:`pair_head` (applied to the B x K slots once per half)."""
    first, rest = head[0], head[1:]
    K, D = x.shape[-2:]
    a = nn.functional.linear(x, first.weight[:, :D], first.bias).flatten(0, 1)   # (B * K, H)
    b = nn.functional.linear(x, first.weight[:, D:]).flatten(0, 1)               # (B * K, H)
    pairs = a.index_select(0, rows * K + left).add_(b.index_select(0, rows * K + right))   # (R, H)
    return rest(pairs)                                                        # (R, out)


def pair_head(head: nn.Sequential, x: torch.Tensor, left: torch.Tensor | None = None,
              right: torch.Tensor | None = None) -> torch.Tensor:
    """``head([x_i, x_j])`` for every ordered pair, x (B, K, D) -> (B, K, K, out); with ``left`` and
    ``right`` (Q,) slot indices, for those Q pairs only -> (B, Q, out).

    The first layer is linear, so W [x_i; x_j] + b = (W_a x_i + b) + W_b x_j: it is applied to the
    K slots once per half and broadcast over the K x K pairs (K times fewer multiply-adds in that
    layer than on the concatenated pairs; the same function up to float rounding)."""
    first, rest = head[0], head[1:]
    D = x.shape[-1]
    a = nn.functional.linear(x, first.weight[:, :D], first.bias)              # (B, K, H)
    b = nn.functional.linear(x, first.weight[:, D:])                          # (B, K, H)
    if left is None:
        return rest(a.unsqueeze(2) + b.unsqueeze(1))
    pairs = torch.index_select(a, 1, left).add_(torch.index_select(b, 1, right))   # (B, Q, H)
    return rest(pairs)                                                        # (B, Q, out)


class MaskDecoder(nn.Module):
    """f_seg: x_i (D) -> mask logits (S, S): a linear map to (C, 4, 4), then stride-2 deconvolutions.

    The maps run channels-last: the same function (outputs equal up to float rounding, ~1e-6), but
    PyTorch's CPU (de)convolutions are about twice as fast in that layout at these channel counts."""

    def __init__(self, dim: int, width: int, size: int):
        super().__init__()
        if size < 4 or size & (size - 1):
            raise ValueError(f"mask size must be a power of two >= 4, got {size}")
        ups = size.bit_length() - 3                    # 4 -> size
        self.c0 = 4 * width
        self.fc = nn.Linear(dim, self.c0 * 16)
        layers: list[nn.Module] = []
        c = self.c0
        for i in range(ups):
            nxt = max(width, c // 2)
            layers += [nn.ConvTranspose2d(c, nxt, 4, 2, 1), nn.GroupNorm(min(8, nxt), nxt), nn.ReLU(inplace=True)]
            c = nxt
        layers.append(nn.Conv2d(c, 1, 3, padding=1))
        self.up = nn.Sequential(*layers)
        self.size = size

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """x (B, K, D) -> mask logits (B, K, S, S)."""
        B, K, D = x.shape
        h = self.fc(x.reshape(B * K, D)).reshape(B * K, self.c0, 4, 4)
        h = torch.relu(h).contiguous(memory_format=torch.channels_last)    # same function, ~2x faster on CPU
        return self.up(h).reshape(B, K, self.size, self.size)
