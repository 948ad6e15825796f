"""Which goal atoms the steps left can still change, under the frame axioms (plan/frame.py).

With the frame axioms an atom none of whose names a step touches (its target, the names held) is
copied from the node it is expanded from. So a positive goal atom that is false (logit <= 0) and
copied by a step stays false until a later step touches one of its names; decoding never makes an
atom with a logit <= 0 true (the invariants only set atoms false). When every skill copies the
atom's predicate and every skill copies ``InHand`` of the names it does not touch (so a name starts
being held only by being a target), a name is touched later only by being a later step's target:
``k`` steps left can change such atoms only if ``k`` names cover them all (:func:`coverable`).
:meth:`~gentp_cli.plan.sampler._Base.reachable` uses it to skip the (skill, target) pairs of a node
none of whose candidates could reach the goal within the search's depth.
"""

from __future__ import annotations

from itertools import combinations

import numpy as np


def coverable(atoms: np.ndarray, names: np.ndarray, k: int) -> np.ndarray:
    """atoms (P, G) bool -- per row, the atoms that must be changed -- and names (G, n) bool -- each
    atom's names -> (P,) bool: can ``k`` names hit every flagged atom of the row (an atom is hit by
    any of its names)? A row with no flagged atom is coverable; with k = 0 only such a row is."""
    atoms = np.asarray(atoms, dtype=bool)
    used = np.flatnonzero(names.any(axis=0))                      # only the goal's names can help
    if k <= 0 or len(used) == 0:
        return ~atoms.any(axis=1)
    sets = list(combinations(used.tolist(), min(k, len(used))))   # larger sets cover at least as much
    hit = np.stack([names[:, list(s)].any(axis=1) for s in sets])  # (subsets, G)
    return (~(atoms[:, None, :] & ~hit[None])).all(axis=2).any(axis=1)
