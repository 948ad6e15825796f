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

One step before the last, :func:`finishable` asks more: not whether one name could touch every goal
atom the step leaves false, but whether one (skill, target) could change them all, with the hand it
may then have (empty, or one name that may be held), under the preconditions and every frame axiom
-- a place after "pick A, place it in the sink, pick the towel" leaves A off the stove and B out of
the sink, and no single step can then change both, though each is one name away.
"""

from __future__ import annotations

from dataclasses import dataclass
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


@dataclass(frozen=True)
class LastStep:
    """What a search's last step copies from its node, over its (skill, target) groups g = s * n + t
    (skill-major, the sampler's skills): the rules of :meth:`~gentp_cli.plan.sampler._Base.kept` as
    tables, read by :func:`finishable`.

    ``allowed`` (S n, 3): may the pair run with the hand empty, holding its target, holding another
    name (the preconditions); ``effects`` (S n, A): atoms the pair may not change; ``bystander``
    (S, A): atoms the skill keeps while none of their names is touched; ``own`` (S n, A): the target's
    own atoms kept while the target is not held; ``pairs`` (S n, A): the target's relations kept at
    false while the target is not held and the other name is not carried; ``args`` (A, n): each
    atom's names; ``first``/``second`` (A,): a binary atom's names (-1 for a unary atom)."""

    allowed: np.ndarray
    effects: np.ndarray
    bystander: np.ndarray
    own: np.ndarray
    pairs: np.ndarray
    args: np.ndarray
    first: np.ndarray
    second: np.ndarray


def finishable(stuck: np.ndarray, surely_false: np.ndarray, may_hold: np.ndarray, want: np.ndarray,
               last: LastStep) -> np.ndarray:
    """Rows (P,) about to be evaluated one step before a search's last -> (P,) bool: can one more
    step after the row's make true every goal atom ``want`` (G,) that the row keeps false?

    ``stuck`` (P, G): the goal atoms false after the row's step for sure (copied from its node at
    false); ``surely_false`` (P, A): every such atom; ``may_hold`` (P, n): the names that may be held
    after it -- at most one is (the invariants keep one), so the last step runs with the hand empty
    or holding one of them. For each such hand and each (skill, target) the preconditions allow with
    it, an atom the last step copies under :class:`LastStep`'s rules stays false; a row none of whose
    (hand, pair) leaves every stuck atom free to change cannot reach the goal in two steps. What is
    unknown before the row is evaluated (the relations that say what rests on the held name) is
    taken at its weakest, so no row that could reach the goal is dropped."""
    P, G = stuck.shape
    n = may_hold.shape[1]
    Sn = last.allowed.shape[0]
    ok = ~stuck.any(axis=1)                                          # nothing to finish: the row may be the goal
    if ok.all() or G == 0:
        return np.ones(P, dtype=bool)
    targets = np.arange(Sn) % n
    skill = np.arange(Sn) // n
    names = last.args[want]                                          # (G, n)
    binary = last.first >= 0
    for h in range(-1, n):
        rows = ~ok if h < 0 else ~ok & may_hold[:, h]
        if not rows.any():
            continue
        cell = np.where(targets == h, 1, 2) if h >= 0 else np.zeros(Sn, dtype=int)
        touched = names[:, targets].T                                # (Sn, G): the pair's target is a name
        if h >= 0:
            touched = touched | names[:, h][None]
        free_target = (targets != h)[:, None]
        keep = last.effects[:, want] | (last.bystander[skill][:, want] & ~touched) \
            | (last.own[:, want] & free_target)                      # (Sn, G), row-independent
        pair = last.pairs[:, want] & free_target                    # (Sn, G), unless a name is carried
        idx = np.flatnonzero(rows)
        carried = np.zeros((len(idx), n), dtype=bool)
        if h >= 0:
            carried[:, h] = True
            on_h = binary & (last.second == h)                           # the relations (x, h)
            maybe = ~surely_false[idx][:, on_h]                          # (p, a): may x rest on or in h
            for j, x in enumerate(last.first[on_h]):
                carried[:, x] |= maybe[:, j]
        hit = (carried.astype(np.int64) @ names.T.astype(np.int64)) > 0      # (p, G): a name carried
        kept = keep[None] | (pair[None] & ~hit[:, None, :])                  # (p, Sn, G)
        done = ~(stuck[idx][:, None, :] & kept).any(axis=2) & last.allowed[np.arange(Sn), cell][None]
        ok[idx] |= done.any(axis=1)
    return ok
