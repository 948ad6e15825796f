"""A Deep-Affordance-Foresight-style baseline (Sec. IV-E): ungrounded skill parameters.

The action is one vector: the skill (one-hot), the target slot (one-hot over K) and the skill
parameter (the 3D point the pixel's ray meets, in metres). A dynamics MLP over the flattened
latent state and the action predicts the next state (as a residual), and a feasibility head
predicts whether the skill succeeds (the affordance). No pixel map. ``param_kind = "vector"``.

With ``TransitionConfig.param_freqs`` F > 0 the point enters as Fourier features
(:func:`param_features`): three raw coordinates among ~1,000 latent inputs are easy for the MLP
to ignore, and a place's outcome turns on where, at the scale of a fixture, the point lies.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from ..data.schema import SKILLS
from ..train.config import TransitionConfig
from .heads import mlp
from .representation import Representation
from .transition import infer_valid

PARAM_DIM = 3
#: Workspace normalisation of the 3D point before its Fourier features: (p - centre) / scale
#: maps the kitchen's reachable points (|x|, |y| < 0.6 m, 0 < z < 0.55 m) into about [-1, 1].
PARAM_CENTRE = (0.0, 0.0, 0.25)
PARAM_SCALE = 0.6


def param_features(param: torch.Tensor, freqs: int) -> torch.Tensor:
    """param (B, 3) metres -> (B, 3) unchanged when ``freqs`` is 0, else (B, 3 + 6 * freqs):
    the normalised point, then sin and cos of pi * 2^k times it for k < ``freqs``."""
    if freqs == 0:
        return param.float()
    p = (param.float() - param.new_tensor(PARAM_CENTRE).float()) / PARAM_SCALE
    ang = p.unsqueeze(-1) * (torch.pi * 2.0 ** torch.arange(freqs, device=p.device)).float()   # (B, 3, F)
    return torch.cat([p, torch.sin(ang).flatten(1), torch.cos(ang).flatten(1)], dim=-1)


class DAFModel(nn.Module):
    """Representation + dynamics MLP + feasibility MLP over (flattened state, action vector)."""

    param_kind = "vector"

    def __init__(self, rep: Representation, cfg: TransitionConfig, n_skills: int = len(SKILLS)):
        super().__init__()
        self.rep, self.cfg, self.n_skills = rep, cfg, n_skills
        K, D = rep.cfg.max_objects, rep.dim
        inp = K * D + n_skills + K + PARAM_DIM * (1 + 2 * cfg.param_freqs)
        hidden = max(256, 2 * D)
        self.dynamics = mlp(inp, hidden, K * D, layers=cfg.layers)
        self.feasible = mlp(inp, hidden, 1, layers=cfg.layers)

    def encode(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        """batch -> x (B, K, D) (f_enc)."""
        return self.rep.encode(batch)

    def decode_symbols(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """x (B, K, D) -> unary (B, K, U), binary (B, K, K, Bn) logits (f_syb)."""
        return self.rep.decode_symbols(x)

    def action_input(self, x: torch.Tensor, skill: torch.Tensor, target_index: torch.Tensor,
                     param: torch.Tensor) -> torch.Tensor:
        """x (B, K, D), skill (B,), target_index (B,), param (B, 3) -> (B, K*D + S + K + 3 (1 + 2F))."""
        K = x.shape[1]
        return torch.cat([x.flatten(1), F.one_hot(skill, self.n_skills).float(),
                          F.one_hot(target_index, K).float(), param_features(param, self.cfg.param_freqs)], dim=-1)

    def transition(self, x: torch.Tensor, skill: torch.Tensor, target_index: torch.Tensor, param: torch.Tensor,
                   valid: torch.Tensor | None = None) -> torch.Tensor:
        """x (B, K, D), skill (B,), target_index (B,), param (B, 3) -> x_next (B, K, D)."""
        valid = infer_valid(x) if valid is None else valid
        delta = self.dynamics(self.action_input(x, skill, target_index, param)).reshape(x.shape)
        return (x + delta) * valid.unsqueeze(-1)

    def feasibility(self, x: torch.Tensor, skill: torch.Tensor, target_index: torch.Tensor,
                    param: torch.Tensor) -> torch.Tensor:
        """x (B, K, D), skill (B,), target_index (B,), param (B, 3) -> (B,) logits of the skill succeeding."""
        return self.feasible(self.action_input(x, skill, target_index, param))[:, 0]
