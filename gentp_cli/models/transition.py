"""The spatially-grounded transition model (Sec. III-C): f_aff and f_trans on a representation.

* ``effect_map(skill, x_target) -> (B, h, w, d)``: f_aff decodes the target's embedding and the
  skill into a map whose every cell is the effect of the skill parameterized by that pixel.
* The map is masked by f_seg(x_target) (the predicted mask's probability at the cell scales the
  feature); a symbol-only representation (no f_seg) leaves it unmasked.
* f_trans, a transformer over the K object tokens (the target's token is the projected effect
  feature at the executed pixel, the others are the current embeddings, plus a role embedding),
  predicts the next embedding of every object as a residual: ``x_next = x + f_trans(...)``.

Pixels are (row, col) in the 128x128 camera frame and map to the nearest cell of the h x w map.
"""

from __future__ import annotations

import torch
from torch import nn

from ..data.schema import SKILLS
from ..train.config import TransitionConfig
from .observation import map_to_pixel, pixel_to_map, resize
from .representation import Representation


class SkillEffectDecoder(nn.Module):
    """f_aff: (skill, x_i) -> an (h, w, d) skill-effect map, by deconvolution from 4x4."""

    def __init__(self, dim: int, n_skills: int, effect_dim: int, size: int, width: int):
        super().__init__()
        if size < 4 or size & (size - 1):
            raise ValueError(f"map size must be a power of two >= 4, got {size}")
        self.skill = nn.Embedding(n_skills, dim)
        self.c0 = 4 * width
        self.fc = nn.Linear(2 * dim, self.c0 * 16)
        layers: list[nn.Module] = []
        c = self.c0
        for _ in range(size.bit_length() - 3):
            nxt = max(width, c // 2)
            layers += [nn.ConvTranspose2d(c, nxt, 4, 2, 1), nn.GroupNorm(min(8, nxt), nxt), nn.ReLU(inplace=True)]
            c = nxt
        layers.append(nn.Conv2d(c, effect_dim, 3, padding=1))
        self.up = nn.Sequential(*layers)

    def forward(self, skill: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
        """skill (B,) long, x (B, D) -> effect map (B, h, w, d)."""
        return self.up[-1](self.hidden(skill, x)).permute(0, 2, 3, 1)

    def hidden(self, skill: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
        """skill (B,) long, x (B, D) -> the map before the last convolution (B, c, h, w)."""
        h = self.fc(torch.cat([x, self.skill(skill)], dim=-1)).reshape(len(x), self.c0, 4, 4)
        return self.up[:-1](torch.relu(h).contiguous(memory_format=torch.channels_last))   # as MaskDecoder

    def at(self, hidden: torch.Tensor, rows: torch.Tensor, cells: torch.Tensor) -> torch.Tensor:
        """:meth:`hidden` maps (B, c, h, w), rows (P,) into them and flat cells (P,) -> the effect
        features (P, d) at those cells: ``forward(...).flatten(1, 2)[rows, cells]``, with the last 3x3
        convolution computed at the P cells only instead of at all h * w (most of f_aff's cost when a
        search needs a few dozen cells of each map)."""
        conv = self.up[-1]
        w = hidden.shape[-1]
        padded = nn.functional.pad(hidden, (1, 1, 1, 1))                        # (B, c, h+2, w+2)
        k = torch.arange(3, device=hidden.device)
        r = (cells // w)[:, None, None] + k[None, :, None]                       # (P, 3, 1)
        c = (cells % w)[:, None, None] + k[None, None, :]                        # (P, 1, 3)
        patches = padded[rows[:, None, None], :, r, c]                           # (P, 3, 3, c)
        patches = patches.permute(0, 3, 1, 2).reshape(len(cells), -1)            # (P, c * 9), as conv.weight
        return nn.functional.linear(patches, conv.weight.reshape(conv.out_channels, -1), conv.bias)


def infer_valid(x: torch.Tensor) -> torch.Tensor:
    """(B, K, D) embeddings -> (B, K) bool: padded slots are exactly zero (see Representation.encode)."""
    return x.abs().sum(-1) > 0


class TokenTransformer(nn.Module):
    """f_trans: object tokens (B, K, D) with the target's token replaced -> next embeddings (B, K, D)."""

    def __init__(self, dim: int, layers: int, heads: int):
        super().__init__()
        self.role = nn.Embedding(2, dim)                 # 0: other object, 1: skill target
        layer = nn.TransformerEncoderLayer(dim, heads, 2 * dim, dropout=0.0, batch_first=True)
        self.body = nn.TransformerEncoder(layer, layers, enable_nested_tensor=False)
        self.out = nn.Linear(dim, dim)

    def forward(self, x: torch.Tensor, target: torch.Tensor, token: torch.Tensor, valid: torch.Tensor) -> torch.Tensor:
        """x (B, K, D), target (B,) slot, token (B, D) target's effect token, valid (B, K) -> (B, K, D)."""
        B, K, _ = x.shape
        rows = torch.arange(B, device=x.device)
        is_target = torch.zeros(B, K, dtype=torch.long, device=x.device)
        is_target[rows, target] = 1
        tokens = x.clone()
        tokens[rows, target] = token
        h = self.body(tokens + self.role(is_target), src_key_padding_mask=~valid)
        return (x + self.out(h)) * valid.unsqueeze(-1)


class GroundedTransition(nn.Module):
    """Ours: representation + f_aff + f_trans. ``param_kind = "pixel"``."""

    param_kind = "pixel"

    def __init__(self, rep: Representation, cfg: TransitionConfig, n_skills: int = len(SKILLS)):
        super().__init__()
        self.rep, self.cfg = rep, cfg
        D = rep.dim
        self.aff = SkillEffectDecoder(D, n_skills, cfg.effect_dim, cfg.map_size, rep.cfg.width)
        self.effect_in = nn.Linear(cfg.effect_dim, D)
        self.trans = TokenTransformer(D, cfg.layers, cfg.heads)

    # -------------------------------------------------------------- the representation's interface
    def encode(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        """batch -> x (B, K, D) (f_enc)."""
        return self.rep.encode(batch)

    def decode_symbols(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """x (B, K, D) -> unary (B, K, U), binary (B, K, K, Bn) logits (f_syb)."""
        return self.rep.decode_symbols(x)

    def decode_mask(self, x: torch.Tensor, valid: torch.Tensor | None = None) -> torch.Tensor:
        """x (B, K, D) -> mask logits (B, K, S, S) (f_seg; with ``valid`` (B, K) only those slots)."""
        return self.rep.decode_mask(x, valid)

    # ------------------------------------------------------------------------------ skill effects
    def effect_map(self, skill: torch.Tensor, x_target: torch.Tensor) -> torch.Tensor:
        """skill (B,) long, x_target (B, D) -> (B, h, w, d) effect features, masked by f_seg(x_target)."""
        return self.aff(skill, x_target) * self.target_mask(x_target).unsqueeze(-1)

    def target_mask(self, x_target: torch.Tensor) -> torch.Tensor:
        """x_target (B, D) -> (B, h, w) predicted mask probability at the map's resolution (ones without f_seg)."""
        B, s = len(x_target), self.cfg.map_size
        if self.rep.seg is None:
            return x_target.new_ones(B, s, s)
        prob = torch.sigmoid(self.rep.decode_mask(x_target.unsqueeze(1)))      # (B, 1, S, S)
        return resize(prob, s)[:, 0]

    def transition(self, x: torch.Tensor, skill: torch.Tensor, target_index: torch.Tensor, pixel: torch.Tensor,
                   valid: torch.Tensor | None = None) -> torch.Tensor:
        """x (B, K, D), skill (B,), target_index (B,), pixel (B, 2) (row, col of the 128x128 frame)
        -> x_next (B, K, D). ``valid`` (B, K) defaults to the non-zero slots of x."""
        valid = infer_valid(x) if valid is None else valid
        rows = torch.arange(len(x), device=x.device)
        x_t = x[rows, target_index]                                            # (B, D)
        fmap = self.effect_map(skill, x_t).flatten(1, 2)                       # (B, h*w, d)
        feat = fmap[rows, pixel_to_map(pixel, self.cfg.map_size)]              # (B, d)
        return self.trans(x, target_index, self.effect_in(feat), valid)

    def transition_all_pixels(self, x: torch.Tensor, skill: int, target: int, mask: torch.Tensor | None = None,
                              threshold: float = 0.5) -> tuple[torch.Tensor, torch.Tensor]:
        """One state x (1, K, D): the next state for every candidate pixel of the target at once.

        Candidates are the map cells where f_seg(x_target) > ``threshold`` (or where ``mask``
        (h, w) bool is True; every cell without f_seg). Returns x_next (P, K, D) and the cells'
        pixels (P, 2) in the 128x128 frame."""
        x_t = x[:, target]                                                     # (1, D)
        sk = torch.tensor([skill], device=x.device)
        fmap = self.effect_map(sk, x_t)[0].flatten(0, 1)                       # (h*w, d)
        if mask is None:
            mask = self.target_mask(x_t)[0] > threshold if self.rep.seg is not None else None
        idx = (torch.nonzero(mask.flatten(), as_tuple=True)[0] if mask is not None
               else torch.arange(fmap.shape[0], device=x.device))
        P = len(idx)
        xs = x.expand(P, -1, -1)
        tgt = torch.full((P,), target, dtype=torch.long, device=x.device)
        x_next = self.trans(xs, tgt, self.effect_in(fmap[idx]), infer_valid(xs))
        return x_next, map_to_pixel(idx, self.cfg.map_size)
