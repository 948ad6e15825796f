"""Physical invariants of the predicate vocabulary: what no real scene's true atoms violate.

The ground-truth predicates of :mod:`gentp_cli.symbols` satisfy these in every state, by their
definitions (a held body rests on nothing) or by physics (one gripper; two bodies are not each on
top of the other):

* ``one_held``: at most one name is ``InHand``;
* ``held_rests``: a held name is neither ``OnTop`` nor ``Inside`` anything;
* ``mutual``: no two names are ``OnTop`` (or ``Inside``) each other;
* ``supports``: a name rests on or is inside at most ``MAX_SUPPORTS`` distinct names.

``benchmarks/invariant_check.py`` counts violations over a dataset's ground-truth labels (none in
the 300-trajectory exploration data and the pretraining data it was measured on). A learned model,
far from its data after a few predicted steps, does predict such states ("held and in the sink",
"on the counter, the sink and the stove at once"); the planner drops them
(``SamplerConfig.invariants``) instead of letting an impossible state reach the goal test.

Truth vectors are in the flattened atom order of :mod:`gentp_cli.plan.symbolic`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..symbols import BINARY, UNARY

MAX_SUPPORTS = 2
NAMES = ("one_held", "held_rests", "mutual", "supports")


def _binary_index(n: int, p: int) -> np.ndarray:
    """(n, n) positions of binary predicate ``p``'s atoms in the flat vector; -1 on the diagonal."""
    U, Bn = len(UNARY), len(BINARY)
    out = np.full((n, n), -1, dtype=np.int64)
    k = 0
    for i in range(n):
        for j in range(n):
            if i != j:
                out[i, j] = n * U + k * Bn + p
                k += 1
    return out


def label_truth(unary: np.ndarray, binary: np.ndarray) -> np.ndarray:
    """Stored labels unary (n, U), binary (n, n, Bn) (1 true, 0 false, -1 none) -> (A,) bool in the
    flattened atom order."""
    n = unary.shape[0]
    off = ~np.eye(n, dtype=bool)
    return np.concatenate([unary.reshape(-1), binary[off].reshape(-1)]) == 1


@dataclass(frozen=True)
class Invariants:
    """The invariants of ``n`` names, evaluated on (P, A) truth matrices."""

    held: np.ndarray        # (n,) flat positions of InHand(x)
    on: np.ndarray          # (n, n) flat positions of OnTop(x, y), -1 on the diagonal
    inside: np.ndarray      # (n, n) flat positions of Inside(x, y), -1 on the diagonal

    @staticmethod
    def build(n: int) -> "Invariants":
        held = np.arange(n) * len(UNARY) + UNARY.index("InHand")
        return Invariants(held, _binary_index(n, BINARY.index("OnTop")), _binary_index(n, BINARY.index("Inside")))

    def _relation(self, truth: np.ndarray, index: np.ndarray) -> np.ndarray:
        """truth (P, A) -> (P, n, n) bool of one binary predicate (False on the diagonal)."""
        rel = truth[:, np.maximum(index, 0)]
        rel[:, index < 0] = False
        return rel

    def violated(self, truth: np.ndarray) -> dict[str, np.ndarray]:
        """truth (P, A) bool -> invariant name -> (P,) bool: does the state violate it."""
        truth = np.asarray(truth, dtype=bool)
        held = truth[:, self.held]                                        # (P, n)
        on, inside = self._relation(truth, self.on), self._relation(truth, self.inside)
        rests = on | inside
        return {"one_held": held.sum(axis=1) > 1,
                "held_rests": (held & rests.any(axis=2)).any(axis=1),
                "mutual": ((on & on.transpose(0, 2, 1)) | (inside & inside.transpose(0, 2, 1))).any(axis=(1, 2)),
                "supports": (rests.sum(axis=2) > MAX_SUPPORTS).any(axis=1)}

    def ok(self, truth: np.ndarray) -> np.ndarray:
        """truth (P, A) bool -> (P,) bool: the states that violate no invariant."""
        return ~np.any(np.stack(list(self.violated(truth).values())), axis=0)

    def explain(self, truth: np.ndarray) -> list[str]:
        """truth (A,) bool -> the names of the invariants the one state violates."""
        return [k for k, v in self.violated(np.asarray(truth)[None]).items() if v[0]]
