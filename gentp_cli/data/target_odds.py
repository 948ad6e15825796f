"""Success-weighted target choice for exploration (beyond the paper, off by default).

The paper draws every step's target uniformly among the task's names. A plan of k steps over N
names is then one of N^k target sequences, and for half the skills most names cannot succeed: a
pick of a fixture (the counter, the stove, the table) never grasps anything. In the 900-trajectory
Cooking data (uniform targets, Thompson skills) "pick food" was tried 1,282 times, "pick food,
place pan" in a row 110 times, and the oracle's four steps "pick food, place pan, pick pan, pour
bowl" once (``gentp data inspect DATA --plan oracle``).

:class:`TargetOdds` counts, per (skill, target, context) -- the context as in :mod:`.skill_odds`,
the set of predicate names that hold -- how often the step was tried and how often it
succeeded, and draws the target of the drawn skill with probability proportional to its posterior
mean success rate (1 + successes) / (2 + attempts). Unlike the skill's Thompson draw (the best
sampled rate wins) this is probability matching: every target that works keeps about an equal
share, and one that keeps failing a small one but never none, so the failures the planner learns
preconditions from stay in the data. The counts carry over the trajectories of one shard, like
the skill odds. Nothing here names a skill, a target or a task.
"""

from __future__ import annotations

from collections import Counter
from typing import Sequence

import numpy as np

from .skill_odds import Context


class TargetOdds:
    """Success counts per (skill, target, context) and draws in proportion to the success rate."""

    def __init__(self) -> None:
        self.tried: Counter = Counter()
        self.ok: Counter = Counter()

    def rate(self, skill: str, target: str, ctx: Context) -> float:
        """The posterior mean success rate of ``skill`` at ``target`` in ``ctx`` (0.5 untried)."""
        return (1 + self.ok[skill, target, ctx]) / (2 + self.tried[skill, target, ctx])

    def weights(self, skill: str, names: Sequence[str], ctx: Context) -> np.ndarray:
        """(len(names),) probabilities of each target for ``skill`` in ``ctx``; they sum to 1."""
        w = np.array([self.rate(skill, t, ctx) for t in names], dtype=np.float64)
        return w / w.sum()

    def draw(self, rng: np.random.Generator, skill: str, names: Sequence[str], ctx: Context) -> str:
        """A target of ``skill`` drawn in proportion to its success rate in ``ctx``."""
        return names[int(rng.choice(len(names), p=self.weights(skill, names, ctx)))]

    def update(self, ctx: Context, skill: str, target: str, success: bool) -> None:
        """Count one attempt of ``skill`` at ``target`` in ``ctx``."""
        self.tried[skill, target, ctx] += 1
        self.ok[skill, target, ctx] += int(success)
