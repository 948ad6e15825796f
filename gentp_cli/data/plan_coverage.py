"""How often an exploration dataset shows a plan's skills in a row, prefix by prefix.

A goal can be in the data (``gentp data inspect --goal``) and still be reached there only by a
route the planner cannot take: Cooking's 900 small trajectories hold ``Cooked(food) &
OnTop(food, bowl)`` in 73 states, yet the oracle's last step -- pour the held pan with the food in
it into the bowl -- happened a handful of times. ``gentp data inspect --plan`` counts, for each
prefix of a plan (``pick food, place pan, pick pan, pour bowl``, or ``oracle`` for the task's
own), the places in the data where those (skill, target) steps follow one another: attempted, and
with every step succeeding; with ``--goal`` also how often the whole plan ended with the goal
holding. A transition model can only learn the effect of a step in the contexts the data shows.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from ..errors import UserError
from ..symbols import Goal
from .schema import SKILLS


@dataclass(frozen=True)
class PlanCoverage:
    """Occurrences of each prefix of a plan as consecutive steps of the data's trajectories."""

    steps: tuple[tuple[str, str], ...]
    attempted: tuple[int, ...]          # prefix k+1 run in a row, any outcome
    succeeded: tuple[int, ...]          # ... with every one of its steps succeeding
    goal_reached: int | None            # whole plan succeeded and the goal held after (None: no goal)
    trajectories: int


def parse_plan(text: str, names: Sequence[str], oracle: Sequence[tuple[str, str]] = ()) -> list[tuple[str, str]]:
    """``"pick food, place pan"`` -> [("pick", "food"), ("place", "pan")]; ``"oracle"`` -> ``oracle``.
    UserError naming the valid skills and names."""
    if text.strip() == "oracle":
        if not oracle:
            raise UserError("--plan oracle: this task spec has no oracle plan; give the steps, e.g. 'pick A, place sink'")
        return list(oracle)
    steps = []
    for part in text.split(","):
        words = part.split()
        if len(words) != 2 or words[0] not in SKILLS or words[1] not in names:
            raise UserError(f"--plan step '{part.strip()}' is not '<skill> <name>' with skill in {', '.join(SKILLS)} "
                            f"and name in {', '.join(names)} (or give 'oracle')")
        steps.append((words[0], words[1]))
    return steps


def _run_length(skill: np.ndarray, target: np.ndarray, ok: np.ndarray, want: list[tuple[int, int]],
                t0: int, need_success: bool) -> int:
    """How many steps of ``want`` match the data's steps from ``t0`` on (T,) arrays."""
    k = 0
    while (k < len(want) and t0 + k < len(skill) and (int(skill[t0 + k]), int(target[t0 + k])) == want[k]
           and (ok[t0 + k] or not need_success)):
        k += 1
    return k


def plan_coverage(root: Path, steps: Sequence[tuple[str, str]], names: Sequence[str],
                  goal: Goal | None = None, episodes: int | None = None) -> PlanCoverage:
    """Count every prefix of ``steps`` over the exploration dataset at ``root`` (trajectories that
    have all ``names``, the task's roles and fixtures; with ``episodes`` only trajectories 0 to
    ``episodes - 1``, a prefix balanced over the layouts)."""
    from ..plan.effects import trajectory_atoms
    from ..plan.symbolic import GoalMask
    mask = GoalMask.build(goal, names) if goal is not None else None
    K = len(steps)
    attempted, succeeded = np.zeros(K, dtype=np.int64), np.zeros(K, dtype=np.int64)
    reached = n_trajs = 0
    for g, order, atoms in trajectory_atoms(root, names):
        if episodes is not None and int(g.attrs["episode_id"]) >= episodes:
            continue
        want = [(SKILLS.index(s), order[list(names).index(t)]) for s, t in steps]
        skill, target, ok = g["actions/skill"][()], g["actions/target"][()], g["success"][()].astype(bool)
        for t0 in range(len(skill)):
            attempted[:_run_length(skill, target, ok, want, t0, False)] += 1
            k = _run_length(skill, target, ok, want, t0, True)
            succeeded[:k] += 1
            if k == K and mask is not None and mask(atoms[t0 + K]):
                reached += 1
        n_trajs += 1
    if n_trajs == 0:
        raise UserError(f"exploration dataset {root} has no trajectory with the names {', '.join(names)}")
    return PlanCoverage(tuple(steps), tuple(int(v) for v in attempted), tuple(int(v) for v in succeeded),
                        reached if mask is not None else None, n_trajs)


def plan_coverage_table(cov: PlanCoverage) -> str:
    """The counts as aligned text lines, one per prefix."""
    labels = [", ".join(f"{s} {t}" for s, t in cov.steps[:k + 1]) for k in range(len(cov.steps))]
    width = max(len(lb) for lb in labels)
    lines = [f"plan coverage (consecutive steps in {cov.trajectories} trajectories):",
             f"  {'prefix':<{width}}  {'attempted':>9}  {'succeeded':>9}"]
    lines += [f"  {lb:<{width}}  {a:>9d}  {s:>9d}" for lb, a, s in zip(labels, cov.attempted, cov.succeeded)]
    if cov.goal_reached is not None:
        lines.append(f"  the whole plan succeeded and the goal held after: {cov.goal_reached}")
    return "\n".join(lines)
