"""How often an exploration dataset's ground truth satisfies a goal, literal by literal and whole.

A transition model learns what its data shows. When the data never holds a goal (Cleaning's
``Inside(towel, microwave) & Soaked(towel)`` in none of the 6,300 states of the small
Rearrangement exploration it shares), the model has to compose the goal from effects it saw apart,
and a planner failing there says more about the data than about the search. ``gentp data inspect
--goal`` prints these counts. Every stored state counts: the first of each trajectory and the one
after each step.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from ..errors import UserError
from ..symbols import Goal


@dataclass(frozen=True)
class Coverage:
    """States and trajectories (with at least one such state) in which a condition holds."""

    label: str
    states: int
    trajectories: int


def goal_coverage(root: Path, goal: Goal, names: Sequence[str]) -> tuple[int, int, list[Coverage]]:
    """(states, trajectories, one :class:`Coverage` per literal and a last one for the whole goal)
    of the exploration dataset at ``root``, whose trajectories name ``names`` (the goal's names)."""
    from ..plan.effects import trajectory_atoms
    from ..plan.symbolic import GoalMask
    mask = GoalMask.build(goal, names)
    labels = [str(lit) for lit in goal.literals] + ["the whole goal"]
    states = np.zeros(len(labels), dtype=np.int64)
    trajs = np.zeros(len(labels), dtype=np.int64)
    n_states = n_trajs = 0
    for _, _, atoms in trajectory_atoms(root, names):
        per = atoms[:, mask.index] == mask.value                                 # (T + 1, L)
        rows = np.concatenate([per, per.all(axis=1, keepdims=True)], axis=1)     # (T + 1, L + 1)
        states += rows.sum(axis=0)
        trajs += rows.any(axis=0)
        n_states, n_trajs = n_states + len(atoms), n_trajs + 1
    if n_trajs == 0:
        raise UserError(f"exploration dataset {root} has no trajectory with the names {', '.join(names)}")
    return n_states, n_trajs, [Coverage(lb, int(s), int(t)) for lb, s, t in zip(labels, states, trajs)]


def coverage_table(n_states: int, n_trajs: int, rows: list[Coverage]) -> str:
    """The counts as aligned text lines."""
    width = max(len(r.label) for r in rows)
    lines = [f"goal coverage (ground truth; {n_states} states in {n_trajs} trajectories):",
             f"  {'literal':<{width}}  {'states':>8}  {'share':>7}  {'trajectories':>12}"]
    for r in rows:
        lines.append(f"  {r.label:<{width}}  {r.states:>8d}  {100.0 * r.states / n_states:>6.2f}%  {r.trajectories:>12d}")
    return "\n".join(lines)
