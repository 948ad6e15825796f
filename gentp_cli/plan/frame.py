"""Frame axioms read off the exploration data: a skill leaves alone the names it does not touch.

A transition model predicts every atom of the next state, also those of names the skill never
touches, and there it is noisy: after "pick B, place B in the sink, pick A" the Rearrangement model
predicts, for 40 of the 48 cells of "place A on the stove", that B is back on the stove (4 put it
nowhere); of the 4 that keep B in the sink one also puts A on the stove -- at the stove's front
edge -- and it is the only goal state, so the search returns it and A falls off the stove's edge (seventeenth and eighteenth sessions, RESULTS.md). The
search looks for the goal among the model's predictions and finds exactly its noise.

The data says what a step leaves alone. A *bystander* atom of a step is one none of whose
arguments is the step's target or a name held when the step starts (a unary atom of another name,
a relation between two other names). For every skill and predicate, the exploration data's steps
give how many bystander atoms there were and how many changed: on the 300-trajectory Rearrangement
data 5 of 44,990 bystander ``OnTop`` atoms changed in a place and 57 of 85,120 in a pick (an object
knocked over), none in a pour. With ``SamplerConfig.frame`` a bystander atom of a (skill, predicate)
that changed in at most ``MAX_RATE`` of at least ``MIN_SEEN`` bystander instances keeps its value in
the parent node (its logit is copied) when the model expands a node; the held names come from the
node's predicted ``InHand`` atoms. Nothing here names a task, an object, a predicate or a skill: a
new task spec gets its own table from its own data.

The same count over the skill's *own target* (its unary atoms, when it is not held at the start)
gives the target frame (``SamplerConfig.target_frame``): in the 900-trajectory Cooking data a pick
changed its target's Cooked in 0 of 7,359 steps and a place its target's in 3 of 4,402, while the
held food the pick hides under the hand is read raw from the next frame, so the model predicts
"pick the cooked food" to uncook it (twenty-sixth session). Such an atom (at most ``MAX_RATE`` of
at least ``MIN_SEEN``) keeps its parent's value too; InHand of a picked target changes and stays
the model's.

The same count over the *relations between the target and a free name* -- a name neither held nor
resting on or in a held name (it travels with the hand) -- gives the target-pair frame
(``SamplerConfig.target_pairs``), per skill, binary predicate, side ((x, target) or (target, x))
and value before the step: on the 300-trajectory Rearrangement data a place made 0 of 8,122 false
``OnTop(x, target)`` true and 2 of 9,597 ``Inside(x, target)``, while a pick made 876 of 2,479 true
``OnTop(target, x)`` false (the picked target leaves its support), so that one is not kept. Without
it the Cleaning model predicts "place in the microwave while holding A" to put the *towel* (in the
sink) into the microwave, and the search returns that plan (thirty-second session). A pour carries
what rests in the held container; that content is not free, so the model's prediction stands.

The same count over the *relations between a held name and a name apart from the target* -- one
that is not the target, not what the target rests on or in (directly or through others), and not
carried -- gives the held-pair frame (``SamplerConfig.held_pairs``), per skill, binary predicate,
side and value before: on the 300-trajectory Rearrangement data a place made 34 of 4,569 such
``OnTop(held, x)`` true (0.7%: the towel is flat, and what is placed on it also touches the counter),
on the Cooking data 205 of 10,301 (2%: a place aimed at the pan on the stove that lands on the
counter), so only Rearrangement's is kept. Without it the 24-epoch Rearrangement Ours predicts
"place A on B" (B in the sink) to put A on the stove, and in 11 of its 19 failed trials the search
returned that plan (forty-third session).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..data.schema import NOT_VISIBLE, SKILLS
from ..errors import UserError
from ..symbols import BINARY, UNARY
from .effects import flat_labels
from .symbolic import atom_arguments, atom_pairs, held_names_index

PREDICATES = UNARY + BINARY
MAX_RATE = 0.01
MIN_SEEN = 100
_IN_HAND = UNARY.index("InHand")


@dataclass(frozen=True)
class Bystanders:
    """Per skill (in :data:`SKILLS` order) and predicate (:data:`PREDICATES`): bystander atoms that
    changed, and bystander atoms seen, (S, len(PREDICATES)) int each."""

    changed: np.ndarray
    seen: np.ndarray
    own_changed: np.ndarray
    """(S, len(UNARY)) int: the unary atoms of a step's target (not held at its start) that changed."""
    own_seen: np.ndarray
    """(S, len(UNARY)) int: ... and those seen."""
    pair_changed: np.ndarray
    """(S, len(BINARY), 2 sides, 2 values before (false, true)) int: the relations between a step's
    target (not held at its start) and a free name that changed (:func:`pair_counts`)."""
    pair_seen: np.ndarray
    """(S, len(BINARY), 2, 2) int: ... and those seen."""
    held_changed: np.ndarray
    """(S, len(BINARY), 2 sides ((held, x), (x, held)), 2 values before) int: the relations between a
    name held at a step's start and a name apart from its target that changed (:func:`held_pair_counts`)."""
    held_seen: np.ndarray
    """(S, len(BINARY), 2, 2) int: ... and those seen."""

    def hold(self) -> np.ndarray:
        """(S, len(PREDICATES)) bool: are a skill's bystander atoms of the predicate kept from the
        parent (see the module docstring)."""
        return (self.seen >= MIN_SEEN) & (self.changed <= MAX_RATE * self.seen)

    def hold_own(self) -> np.ndarray:
        """(S, len(UNARY)) bool: are a skill's target's own atoms of the unary predicate kept from the
        parent (the target frame)."""
        return (self.own_seen >= MIN_SEEN) & (self.own_changed <= MAX_RATE * self.own_seen)

    def hold_pairs(self) -> np.ndarray:
        """(S, len(BINARY), 2, 2) bool: does a skill's relation (predicate, side, value before) between
        its target and a free name keep the parent's value (the target-pair frame)?"""
        return (self.pair_seen >= MIN_SEEN) & (self.pair_changed <= MAX_RATE * self.pair_seen)

    def hold_held(self) -> np.ndarray:
        """(S, len(BINARY), 2, 2) bool: does a skill's relation (predicate, side, value before) between
        a held name and a name apart from its target keep the parent's value (the held-pair frame)?"""
        return (self.held_seen >= MIN_SEEN) & (self.held_changed <= MAX_RATE * self.held_seen)

    def table(self) -> dict[str, dict[str, list[int]]]:
        """skill -> predicate -> [changed, seen] (for logs and notes)."""
        return {s: {p: [int(self.changed[i, k]), int(self.seen[i, k])] for k, p in enumerate(PREDICATES)}
                for i, s in enumerate(SKILLS)}


def step_counts(unary: np.ndarray, binary: np.ndarray, targets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A trajectory's labels, unary (T + 1, N, U), binary (T + 1, N, N, B) (1 true), and its steps'
    target slots (T,) -> per step and predicate the bystander atoms that changed and those seen,
    (T, len(PREDICATES)) int each."""
    T, N = len(targets), unary.shape[1]
    involved = unary[:-1, :, _IN_HAND] == 1                                     # (T, N) held at the start
    involved[np.arange(T), targets] = True
    free = ~involved
    pair = free[:, :, None] & free[:, None, :] & ~np.eye(N, dtype=bool)          # (T, N, N)
    du = (unary[1:] != unary[:-1]) & free[..., None]                            # (T, N, U)
    db = (binary[1:] != binary[:-1]) & pair[..., None]                          # (T, N, N, B)
    changed = np.concatenate([du.sum(axis=1), db.sum(axis=(1, 2))], axis=1)
    seen = np.concatenate([np.repeat(free.sum(axis=1)[:, None], len(UNARY), axis=1),
                           np.repeat(pair.sum(axis=(1, 2))[:, None], len(BINARY), axis=1)], axis=1)
    return changed, seen


def own_counts(unary: np.ndarray, targets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A trajectory's unary labels (T + 1, N, U) (1 true) and its steps' target slots (T,) -> per
    step the target's own unary atoms that changed and those seen (0 when the target is held at the
    step's start), (T, U) int each."""
    T = len(targets)
    before, after = unary[:-1][np.arange(T), targets], unary[1:][np.arange(T), targets]     # (T, U)
    free = (before[:, _IN_HAND] != 1)[:, None]
    return ((after != before) & free).astype(np.int64), np.repeat(free, unary.shape[2], axis=1).astype(np.int64)


def pair_counts(unary: np.ndarray, binary: np.ndarray, targets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A trajectory's labels, unary (T + 1, N, U), binary (T + 1, N, N, B) (1 true, 0 false, -1 no
    label), and its steps' target slots (T,) -> per step, binary predicate, side (0: (x, target),
    1: (target, x)) and value before (0, 1) the relations between the target (not held at the
    step's start) and a free name x (not held, not on or in a held name) that changed, and those
    seen, (T, len(BINARY), 2, 2) int each."""
    T = len(targets)
    steps = np.arange(T)
    N = unary.shape[1]
    held = unary[:-1, :, _IN_HAND] == 1                                          # (T, N)
    free = ~carried_names(flat_labels(unary[:-1], binary[:-1], range(N)), N)
    free[steps, targets] = False
    free &= ~held[steps, targets][:, None]                                      # a held target: none
    changed = np.zeros((T, binary.shape[-1], 2, 2), dtype=np.int64)
    seen = np.zeros_like(changed)
    sides = ((binary[:-1][steps, :, targets], binary[1:][steps, :, targets]),   # (T, N, B): (x, target)
             (binary[:-1][steps, targets, :], binary[1:][steps, targets, :]))   # (target, x)
    for side, (before, after) in enumerate(sides):
        for value in (0, 1):
            keep = free[..., None] & (before == value) & (after >= 0)
            seen[:, :, side, value] = keep.sum(axis=1)
            changed[:, :, side, value] = (keep & (after != value)).sum(axis=1)
    return changed, seen


def resting_on(rel: np.ndarray) -> np.ndarray:
    """(..., N, N) bool, [y, x]: y is on or in x -> (..., N, N): y rests on or in x directly or
    through others (the transitive closure)."""
    out = rel.copy()
    for _ in range(rel.shape[-1] - 1):
        nxt = out | (out[..., :, :, None] & rel[..., None, :, :]).any(axis=-2)
        if (nxt == out).all():
            break
        out = nxt
    return out


def apart_names(rel: np.ndarray, carried: np.ndarray) -> np.ndarray:
    """Per state, rel (T, N, N) ([y, x]: y on or in x) and carried (T, N) (:func:`carried_names`) ->
    (T, N targets, N) bool: per possible target, the names apart from it -- not it, not what it rests
    on or in (:func:`resting_on`), not carried."""
    apart = ~carried[:, None, :] & ~resting_on(rel)
    idx = np.arange(rel.shape[-1])
    apart[:, idx, idx] = False
    return apart


def held_pair_counts(unary: np.ndarray, binary: np.ndarray, targets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A trajectory's labels, unary (T + 1, N, U), binary (T + 1, N, N, B) (1 true, 0 false, -1 no
    label), and its steps' target slots (T,) -> per step, binary predicate, side (0: (held, x),
    1: (x, held)) and value before (0, 1) the relations between a name held at the step's start and
    a name x apart from the target (:func:`apart_names`) that changed, and those seen, (T, len(BINARY),
    2, 2) int each."""
    T, N = len(targets), unary.shape[1]
    held = unary[:-1, :, _IN_HAND] == 1                                          # (T, N)
    carried = carried_names(flat_labels(unary[:-1], binary[:-1], range(N)), N)
    apart = apart_names((binary[:-1] == 1).any(axis=-1), carried)[np.arange(T), targets]   # (T, N)
    pair = held[:, :, None] & apart[:, None, :]                                  # (T, held, x)
    changed = np.zeros((T, binary.shape[-1], 2, 2), dtype=np.int64)
    seen = np.zeros_like(changed)
    for side, (before, after) in enumerate(((binary[:-1], binary[1:]),
                                            (binary[:-1].transpose(0, 2, 1, 3), binary[1:].transpose(0, 2, 1, 3)))):
        for value in (0, 1):
            keep = pair[..., None] & (before == value) & (after >= 0)                # (T, N, N, B)
            seen[:, :, side, value] = keep.sum(axis=(1, 2))
            changed[:, :, side, value] = (keep & (after != value)).sum(axis=(1, 2))
    return changed, seen


def fit(root: Path) -> Bystanders:
    """Count, over an exploration dataset's ground-truth labels, the bystander atoms each skill
    changed, per predicate (every name of every trajectory: the counts are over predicates, not names)."""
    from ..data.reader import decode, open_dataset
    ds = open_dataset(Path(root), "explore", verify=False)
    changed = np.zeros((len(SKILLS), len(PREDICATES)), dtype=np.int64)
    seen = np.zeros_like(changed)
    own_changed = np.zeros((len(SKILLS), len(UNARY)), dtype=np.int64)
    own_seen = np.zeros_like(own_changed)
    pair_changed = np.zeros((len(SKILLS), len(BINARY), 2, 2), dtype=np.int64)
    pair_seen = np.zeros_like(pair_changed)
    held_changed, held_seen = np.zeros_like(pair_changed), np.zeros_like(pair_changed)
    for rec in ds.records():
        with ds.open(rec) as h5:
            for i in range(rec["start"], rec["stop"]):
                g = h5[f"traj_{i}"]
                skills, targets = g["actions/skill"][()].astype(np.int64), g["actions/target"][()].astype(np.int64)
                unary, binary = g["labels/unary"][()], g["labels/binary"][()]
                c, n = step_counts(unary, binary, targets)
                visible = np.array([r != NOT_VISIBLE for r in decode(g["reason"][()])], dtype=bool)
                np.add.at(changed, skills[visible], c[visible])
                np.add.at(seen, skills[visible], n[visible])
                c, n = own_counts(unary, targets)
                np.add.at(own_changed, skills[visible], c[visible])
                np.add.at(own_seen, skills[visible], n[visible])
                c, n = pair_counts(unary, binary, targets)
                np.add.at(pair_changed, skills[visible], c[visible])
                np.add.at(pair_seen, skills[visible], n[visible])
                c, n = held_pair_counts(unary, binary, targets)
                np.add.at(held_changed, skills[visible], c[visible])
                np.add.at(held_seen, skills[visible], n[visible])
    if seen.sum() == 0:
        raise UserError(f"exploration dataset {root} has no attempted skill to read frame axioms from")
    return Bystanders(changed, seen, own_changed, own_seen, pair_changed, pair_seen, held_changed, held_seen)


def pair_masks(hold_pairs: np.ndarray, n: int, rows: list[int]) -> np.ndarray:
    """:meth:`Bystanders.hold_pairs` (S, len(BINARY), 2, 2), n names and the skills of a sampler (their
    rows in :data:`SKILLS` order) -> (2, len(rows) * n, A) bool over (skill, target) groups and the
    flattened atoms: [v, g, a] is atom a a relation of group g's target (on either side) that keeps
    the parent's value when that value is v (0 false, 1 true)."""
    first, second = atom_pairs(n)
    _, pred = atom_arguments(n)
    binary = first >= 0
    p = np.where(binary, pred - len(UNARY), 0)
    hold = np.asarray(hold_pairs, dtype=bool)[rows]                                  # (S', B, 2, 2)
    out = np.zeros((2, len(rows), n, len(first)), dtype=bool)
    for t in range(n):
        for side, pos in enumerate((second, first)):                                # (x, t), (t, x)
            on = binary & (pos == t)
            out[:, :, t] |= np.moveaxis(hold[:, p, side, :], -1, 0) & on             # (2, S', A)
    return out.reshape(2, len(rows) * n, -1)


def held_masks(hold_held: np.ndarray, n: int, rows: list[int]) -> np.ndarray:
    """:meth:`Bystanders.hold_held` (S, len(BINARY), 2, 2), n names and the skills of a sampler (their
    rows in :data:`SKILLS` order) -> (2 values, 2 sides, len(rows), A) bool over the flattened atoms:
    [v, side, s, a] is atom a a relation whose predicate skill s keeps at value v when it holds between
    a held name and a name apart from the target on that side (0: (held, x), 1: (x, held))."""
    first, _ = atom_pairs(n)
    _, pred = atom_arguments(n)
    binary = first >= 0
    p = np.where(binary, pred - len(UNARY), 0)
    hold = np.asarray(hold_held, dtype=bool)[rows][:, p]                               # (S', A, 2, 2)
    return np.transpose(hold, (3, 2, 0, 1)) & binary


def node_apart(truth: np.ndarray, n: int) -> np.ndarray:
    """Decoded truth (N, A) of states over n names -> (N, n targets, n) bool: per possible target, the
    names apart from it (:func:`apart_names`)."""
    first, second = atom_pairs(n)
    _, pred = atom_arguments(n)
    rel = np.zeros((len(truth), n, n), dtype=bool)
    for b in range(len(BINARY)):                               # each (first, second) once per predicate
        idx = np.flatnonzero((first >= 0) & (pred == len(UNARY) + b))
        rel[:, first[idx], second[idx]] |= truth[:, idx]
    return apart_names(rel, carried_names(truth, n))


def carried_names(truth: np.ndarray, n: int) -> np.ndarray:
    """Decoded truth (N, A) of states over n names -> (N, n) bool: the names held or resting on or in
    a held name (they travel with the hand; none of them is free for the target-pair frame)."""
    held = truth[:, held_names_index(n)]                                              # (N, n)
    first, second = atom_pairs(n)
    binary = np.flatnonzero(first >= 0)
    on_held = truth[:, binary] & held[:, second[binary]]                              # (N, Ab)
    carried = held.copy()
    for k in range(n):
        carried[:, k] |= on_held[:, first[binary] == k].any(axis=1)
    return carried
