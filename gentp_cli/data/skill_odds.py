"""Adaptive skill choice for exploration (beyond the paper, off by default): Thompson sampling of
each skill's success in the current symbolic context.

Uniform random skills waste half of the exploration on skills that cannot succeed where the robot
is: in the 300-trajectory Rearrangement data (uniform, 6,000 steps) 3,028 steps were a place or a
pour with nothing held or a pick while holding something, and only 21 steps left B on the sink and
18 A on the stove, the two effects the task's goal is made of (thompson: 1,616, 43 and 36;
``benchmarks/explore_stats.py``).

:class:`SkillOdds` counts, for every skill and *context*, how often the skill was tried and how
often it succeeded; the context is the set of predicate names that hold for some atom of the true
state (e.g. ``{OnTop, Inside}`` with the hand empty, ``{InHand, OnTop}`` while holding). The next
skill is drawn by Thompson sampling: a success rate from Beta(1 + successes, 1 + failures) for every
skill, and the highest wins. The paper's rule "never the same skill twice in a row" is dropped: the
counts learn that a pick after a successful pick fails, and with the rule every failed pick (982
of the 1,509 empty-hand picks of the uniform data: nothing grasped, blocked, unreachable, a
fixture as target) is followed by a place or a pour with an empty hand, which cannot succeed (a first Thompson run on the same task that kept the rule:
997 of its 2,070 places had an empty hand). A skill that fails in a context is tried there less
and less, but never not at all: the data still holds the failures the planner learns
preconditions from. Nothing here names a skill, a predicate or a task; the contexts are whatever
the task's vocabulary gives. The target and the pixel stay uniform.
"""

from __future__ import annotations

from collections import Counter
from typing import Sequence

import numpy as np

from ..symbols import BINARY, UNARY

Context = tuple[str, ...]


def context(unary: np.ndarray, binary: np.ndarray) -> Context:
    """unary (N, U), binary (N, N, B) int8 labels (1 true) -> the sorted names of the predicates
    true for at least one atom."""
    held = [p for k, p in enumerate(UNARY) if (unary[:, k] == 1).any()]
    held += [p for k, p in enumerate(BINARY) if (binary[..., k] == 1).any()]
    return tuple(sorted(held))


class SkillOdds:
    """Success counts per (skill, context) and Thompson draws over them."""

    def __init__(self, skills: Sequence[str]):
        self.skills = tuple(skills)
        self.tried: Counter = Counter()
        self.ok: Counter = Counter()

    def draw(self, rng: np.random.Generator, ctx: Context) -> str:
        """The skill with the highest success rate sampled from its Beta posterior in ``ctx``."""
        rates = [rng.beta(1 + self.ok[s, ctx], 1 + self.tried[s, ctx] - self.ok[s, ctx]) for s in self.skills]
        return self.skills[int(np.argmax(rates))]

    def update(self, ctx: Context, skill: str, success: bool) -> None:
        """Count one attempt of ``skill`` in ``ctx``."""
        self.tried[skill, ctx] += 1
        self.ok[skill, ctx] += int(success)

    def rate(self, skill: str, ctx: Context) -> float:
        """The posterior mean success rate of ``skill`` in ``ctx``."""
        return (1 + self.ok[skill, ctx]) / (2 + self.tried[skill, ctx])
