"""Physical invariants of the predicate vocabulary: what no real scene's true atoms violate.

The ground-truth predicates of :mod:`gentp_cli.symbols` satisfy these in every state, by their
definitions (a held body rests on nothing) or by physics (one gripper; two bodies are not each on
top of the other):

* ``one_held``: at most one name is ``InHand``;
* ``held_rests``: a held name is neither ``OnTop`` nor ``Inside`` anything;
* ``mutual``: no two names are ``OnTop`` (or ``Inside``) each other;
* ``supports``: a name rests on or is inside at most ``MAX_SUPPORTS`` distinct names;
* ``one_fixture``: an object rests on or is inside at most one fixture (fixtures do not overlap;
  in the data a second support is always an object, e.g. a towel over food and the counter).

``benchmarks/invariant_check.py`` counts violations over a dataset's ground-truth labels: none in
14,400 states (small pretraining data, two 300-trajectory Rearrangement exploration datasets). A learned model,
far from its data after a few predicted steps, does predict such states ("held and in the sink",
"on the counter, the sink and the stove at once"). Rejecting them is too blunt: nearly every
predicted place also keeps a stale or neighbouring support (A on the stove *and* the counter), so
no plan would survive. :meth:`Invariants.project` instead decodes the most likely state that
satisfies them (``SamplerConfig.invariants``): of conflicting atoms the less likely ones are set
false, and the state's confidence is that of the values kept, so a state that needed a large
repair is less confident.

Truth vectors are in the flattened atom order of :mod:`gentp_cli.plan.symbolic`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..symbols import BINARY, UNARY
from .symbolic import flatten, held_names_index

MAX_SUPPORTS = 2
NAMES = ("one_held", "held_rests", "mutual", "supports", "one_fixture")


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
    flattened atom order (:func:`~.symbolic.flatten`)."""
    import torch
    n = unary.shape[0]
    return flatten(torch.from_numpy(unary)[None], torch.from_numpy(binary)[None], n)[0].numpy() == 1


def _softplus(x: np.ndarray) -> np.ndarray:
    return np.logaddexp(0.0, x)


@dataclass(frozen=True)
class Invariants:
    """The invariants of ``n`` names (the first ``n_roles`` objects, the rest fixtures), on (P, A)
    truth or logit matrices."""

    held: np.ndarray        # (n,) flat positions of InHand(x)
    on: np.ndarray          # (n, n) flat positions of OnTop(x, y), -1 on the diagonal
    inside: np.ndarray      # (n, n) flat positions of Inside(x, y), -1 on the diagonal
    fixture: np.ndarray     # (n,) bool: which names are fixtures

    @staticmethod
    def build(n: int, n_roles: int | None = None) -> "Invariants":
        """``n_roles`` None: every name counts as an object (``one_fixture`` never applies)."""
        held = held_names_index(n)
        fixture = np.arange(n) >= (n if n_roles is None else n_roles)
        return Invariants(held, _binary_index(n, BINARY.index("OnTop")), _binary_index(n, BINARY.index("Inside")),
                          fixture)

    def _relation(self, values: np.ndarray, index: np.ndarray, fill) -> np.ndarray:
        """values (P, A) -> (P, n, n) of one binary predicate, ``fill`` on the diagonal."""
        rel = values[:, np.maximum(index, 0)]
        rel[:, index < 0] = fill
        return rel

    def violated(self, truth: np.ndarray) -> dict[str, np.ndarray]:
        """truth (P, A) bool -> invariant name -> (P,) bool: does the state violate it."""
        truth = np.asarray(truth, dtype=bool)
        held = truth[:, self.held]                                        # (P, n)
        on, inside = self._relation(truth, self.on, False), self._relation(truth, self.inside, False)
        rests = on | inside
        objects = ~self.fixture
        return {"one_held": held.sum(axis=1) > 1,
                "held_rests": (held & rests.any(axis=2)).any(axis=1),
                "mutual": ((on & on.transpose(0, 2, 1)) | (inside & inside.transpose(0, 2, 1))).any(axis=(1, 2)),
                "supports": (rests.sum(axis=2) > MAX_SUPPORTS).any(axis=1),
                "one_fixture": (rests[:, objects][:, :, self.fixture].sum(axis=2) > 1).any(axis=1)}

    def ok(self, truth: np.ndarray) -> np.ndarray:
        """truth (P, A) bool -> (P,) bool: the states that violate no invariant."""
        return ~np.any(np.stack(list(self.violated(truth).values())), axis=0)

    def explain(self, truth: np.ndarray) -> list[str]:
        """truth (A,) bool -> the names of the invariants the one state violates."""
        return [k for k, v in self.violated(np.asarray(truth)[None]).items() if v[0]]

    def project(self, logits: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """logits (P, A) -> (truth (P, A) bool satisfying every invariant, confidence (P,)).

        Greedy, in order: only the most likely InHand stays; a held name rests nowhere unless its
        most likely support beats holding it (then it is not held); of x-on-y and y-on-x the more
        likely stays; an object keeps its most likely fixture; a name keeps its ``MAX_SUPPORTS``
        most likely supports. Confidence: the geometric mean over all atoms of the probability of
        the value kept (as :func:`~.symbolic.truth_and_confidence`, which it equals when nothing
        is repaired)."""
        L = np.asarray(logits, dtype=np.float64)
        P, n = L.shape[0], len(self.held)
        H = L[:, self.held]                                                        # (P, n)
        ON, IN = self._relation(L, self.on, -np.inf), self._relation(L, self.inside, -np.inf)
        S = np.maximum(ON, IN)                                                     # support logits
        names = np.arange(n)
        held = (H > 0) & (names[None] == H.argmax(axis=1)[:, None])
        held &= ~(S.max(axis=2) > H)
        on, inside = (ON > 0) & ~held[:, :, None], (IN > 0) & ~held[:, :, None]
        upper = names[:, None] < names[None, :]
        for rel, V in ((on, ON), (inside, IN)):
            both = rel & rel.transpose(0, 2, 1)
            weaker = (V < V.transpose(0, 2, 1)) | ((V == V.transpose(0, 2, 1)) & ~upper[None])
            rel &= ~(both & weaker)
        rests = on | inside
        Sf = np.where(rests & self.fixture[None, None, :], S, -np.inf)
        best = Sf.argmax(axis=2)                                                   # (P, n)
        keep = ~self.fixture[None, None, :] | (names[None, None, :] == best[:, :, None]) | self.fixture[None, :, None]
        on &= keep
        inside &= keep
        rests = on | inside
        rank = np.argsort(np.argsort(-np.where(rests, S, -np.inf), axis=2, kind="stable"), axis=2)
        on &= rank < MAX_SUPPORTS
        inside &= rank < MAX_SUPPORTS
        truth = L > 0
        truth[:, self.held] = held
        off = self.on >= 0
        truth[:, self.on[off]] = on[:, off]
        truth[:, self.inside[off]] = inside[:, off]
        logp = -_softplus(np.where(truth, -L, L))                               # log P(value kept)
        return truth, np.exp(logp.mean(axis=1))
