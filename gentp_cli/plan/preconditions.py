"""Skill preconditions read off the exploration data: how often a skill succeeds given who is held.

A transition model trained on random exploration predicts an effect for every skill it is asked
about, also where the skill cannot run: a pick while the hand is already full, a place with an
empty hand. The simulator refuses those ("already holding", "not holding") and nothing changes,
but the held object is hidden under the hand, so the learned state cannot tell; the search then
builds plans out of impossible steps.

The exploration data says when a skill runs. For every skill, every *hand cell* -- nothing is
held (``empty``), the skill's own target is held (``target``), another name is held (``other``) --
and both kinds of target (a movable object, a fixture), the ground-truth labels before each
attempted step give the successes and the attempts (steps whose target was not visible are not
attempts). In the search the hand cell comes from the node's predicted ``InHand`` atoms and the
kind from the task spec (its roles, then its fixtures); a (skill, target) whose cell has at least
``MIN_ATTEMPTS`` attempts and a success rate below ``MIN_SUCCESS`` is not evaluated (a cell the
data hardly visits stays allowed: the data does not know). Nothing here names a task, an object
or a skill: a new skill or task spec gets its own counts from its own data.

On the 300-trajectory Rearrangement data: a pick succeeds on an object with an empty hand (525 of
669), never with a full hand (0 of 434) or on a fixture (0 of 838); a place never with an empty
hand (0 of 1222); a pour never (no container in that task).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..data.schema import FIXTURES, NOT_VISIBLE, SKILLS
from ..errors import UserError
from ..symbols import UNARY

CELLS = ("empty", "target", "other")
KINDS = ("object", "fixture")
MIN_SUCCESS = 0.02
MIN_ATTEMPTS = 5
_IN_HAND = UNARY.index("InHand")


def hand_cell(held: np.ndarray, target: int) -> int:
    """held (n,) bool (InHand per name), a target slot -> index into :data:`CELLS`."""
    if not held.any():
        return 0
    return 1 if held[target] else 2


@dataclass(frozen=True)
class Preconditions:
    """Per skill (in :data:`SKILLS` order), hand cell and target kind: successes and attempts,
    (S, 3, 2, 2) int."""

    counts: np.ndarray

    def possible(self) -> np.ndarray:
        """(S, 3, 2) bool: may the skill succeed in the cell on the kind (see the module docstring)."""
        s, a = self.counts[..., 0], self.counts[..., 1]
        return (a < MIN_ATTEMPTS) | (s >= MIN_SUCCESS * a)

    def allowed(self, held: np.ndarray, fixture: np.ndarray) -> np.ndarray:
        """held (n,) bool (InHand per name), fixture (n,) bool -> (S * n,) bool over (skill, target)
        in skill-major order: may the skill succeed on that target."""
        n = len(held)
        cells = np.array([hand_cell(held, t) for t in range(n)])
        return self.possible()[:, cells, np.asarray(fixture, dtype=int)].reshape(-1)

    def table(self) -> dict[str, dict[str, list[int]]]:
        """skill -> "cell/kind" -> [successes, attempts] (for logs and notes)."""
        return {s: {f"{c}/{k}": [int(v) for v in self.counts[i, j, m]] for j, c in enumerate(CELLS)
                    for m, k in enumerate(KINDS)} for i, s in enumerate(SKILLS)}


def fit(root: Path) -> Preconditions:
    """Count successes and attempts per (skill, hand cell, target kind) over an exploration
    dataset's labels."""
    from ..data.reader import decode, open_dataset
    ds = open_dataset(Path(root), "explore", verify=False)
    counts = np.zeros((len(SKILLS), len(CELLS), len(KINDS), 2), dtype=np.int64)
    for rec in ds.records():
        with ds.open(rec) as h5:
            for i in range(rec["start"], rec["stop"]):
                g = h5[f"traj_{i}"]
                held = g["labels/unary"][:, :, _IN_HAND] == 1                    # (T + 1, N)
                fixture = [int(nm in FIXTURES) for nm in decode(g["objects/names"][()])]
                reasons = decode(g["reason"][()])
                for t, (s, tg, ok) in enumerate(zip(g["actions/skill"][()], g["actions/target"][()], g["success"][()])):
                    if reasons[t] == NOT_VISIBLE:
                        continue
                    c = hand_cell(held[t], int(tg))
                    counts[int(s), c, fixture[int(tg)]] += (int(bool(ok)), 1)
    if counts[..., 1].sum() == 0:
        raise UserError(f"exploration dataset {root} has no attempted skill to learn preconditions from")
    return Preconditions(counts)
