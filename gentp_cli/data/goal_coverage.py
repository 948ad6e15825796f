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
from typing import Iterator

import numpy as np

from ..errors import UserError
from ..symbols import Goal, parse_goal


@dataclass(frozen=True)
class Coverage:
    """States and trajectories (with at least one such state) in which a condition holds."""

    label: str
    states: int
    trajectories: int


def _predicate_tables(root: Path) -> Iterator[tuple[list[str], np.ndarray]]:
    """Per trajectory: its atom keys and its ground truth (T + 1, A) bool, without the images."""
    from .reader import decode, open_dataset
    ds = open_dataset(Path(root), "explore", verify=False)
    for rec in ds.records():
        with ds.open(rec) as h5:
            for i in range(rec["start"], rec["stop"]):
                g = h5[f"traj_{i}/predicates"]
                yield decode(g.attrs["atoms"]), np.asarray(g[()], dtype=bool)


def _holds(goal: Goal, keys: list[str], truth: np.ndarray) -> list[np.ndarray]:
    """Per literal of ``goal``: (T + 1,) bool, the literal holds in the state (a missing atom: false)."""
    col = {k: j for j, k in enumerate(keys)}
    out = []
    for lit in goal.literals:
        j = col.get(lit.key())
        value = truth[:, j] if j is not None else np.zeros(len(truth), dtype=bool)
        out.append(value if lit.positive else ~value)
    return out


def goal_coverage(root: Path, goal_text: str, names: list[str]) -> tuple[int, int, list[Coverage]]:
    """(states, trajectories, one :class:`Coverage` per literal and a last one for the whole goal)
    of the exploration dataset at ``root``; the goal is parsed over ``names`` (UserError if bad)."""
    goal = parse_goal(goal_text, names)
    labels = [str(lit) for lit in goal.literals] + ["the whole goal"]
    states = np.zeros(len(labels), dtype=np.int64)
    trajs = np.zeros(len(labels), dtype=np.int64)
    n_states = n_trajs = 0
    for keys, truth in _predicate_tables(root):
        per = _holds(goal, keys, truth)
        rows = np.stack(per + [np.logical_and.reduce(per)])                      # (L + 1, T + 1)
        states += rows.sum(axis=1)
        trajs += rows.any(axis=1)
        n_states, n_trajs = n_states + truth.shape[0], n_trajs + 1
    if n_trajs == 0:
        raise UserError(f"exploration dataset {root} has no trajectory")
    return n_states, n_trajs, [Coverage(lb, int(s), int(t)) for lb, s, t in zip(labels, states, trajs)]


def coverage_table(n_states: int, n_trajs: int, rows: list[Coverage]) -> str:
    """The counts as aligned text lines."""
    width = max(len(r.label) for r in rows)
    lines = [f"goal coverage (ground truth; {n_states} states in {n_trajs} trajectories):",
             f"  {'literal':<{width}}  {'states':>8}  {'share':>7}  {'trajectories':>12}"]
    for r in rows:
        lines.append(f"  {r.label:<{width}}  {r.states:>8d}  {100.0 * r.states / n_states:>6.2f}%  {r.trajectories:>12d}")
    return "\n".join(lines)
