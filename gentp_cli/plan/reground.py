"""``--reground``: before each executed step of a plan made on an earlier frame, when the step's
pixel no longer lies on its target in the real observation of now, choose the pixel again there,
keeping the plan's skill and target.

A plan's later steps carry parameters chosen in imagined states: Ours' pixels come from the
observed segmentation of the frame planned from wherever the model says the object has not
moved, DAF's points are sampled once from that frame's masks. When the world moves differently
from the imagination (the food placed in the pan, then picked "where it was"), the pixel points at
the table. Regrounding runs Alg. 1 once at the root of the current frame and takes, among the
candidates of the planned (skill, target), the one whose predicted state agrees with the planned
step's predicted state on the most atoms (ties: the more confident). A pixel still on its target
is kept: moving it would trade the place the search chose for one read off a frame in which the
hand may hide what it holds. The plan itself -- which skills, on which targets, in which order --
does not change; that is ``--replan``'s job.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .planner import encode_root, nearest_pixel
from .sampler_config import SamplerConfig
from .search import Candidate
from .symbolic import true_atoms


def closest_candidate(cands: Sequence[Candidate], names: Sequence[str], planned: Sequence[str]) -> Candidate | None:
    """The candidate whose predicted true atoms differ least from ``planned`` (atom keys); ties go to
    the more confident, then to the first. None when there is none."""
    want = set(planned)

    def score(c: Candidate) -> tuple[int, float]:
        return -len(set(true_atoms(np.asarray(c.symbols), names)) ^ want), c.confidence

    return max(cands, key=score, default=None)


def reground_pixel(lm, frame, names: Sequence[str], row: dict, scfg: SamplerConfig, seed: int,
                   n_roles: int | None, avoid: Sequence[tuple[str, str, Sequence[int]]] = (),
                   avoid_radius: float = 0.0) -> list[int] | None:
    """The (row, col) of ``frame`` at which the plan step ``row`` (skill, target, pixel, predicted
    atoms; :func:`~.planner.step_rows`) is expected to do what was planned, when its planned pixel no
    longer lies on its target there; None when it still does, or when the pair has no candidate at
    this frame (e.g. the skill preconditions rule it out given the hand read there). ``avoid``: the
    episode's failed (skill, target, pixel), left out as in :func:`~.planner.encode_root`."""
    if frame.name_at(tuple(row["pixel"])) == row["target"]:
        return None
    x, _, _, sampler = encode_root(lm, frame, names, scfg, seed, n_roles, avoid, avoid_radius)
    cands = [c for c in sampler.expand(x) if c.skill == row["skill"] and names[c.target] == row["target"]]
    best = closest_candidate(cands, names, row["predicted"])
    if best is None:
        return None
    if lm.model.param_kind == "pixel":
        return [int(best.param[0]), int(best.param[1])]
    return nearest_pixel(frame, best.param)
