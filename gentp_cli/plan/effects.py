"""Skill effects read off the exploration data: which atoms a (skill, target) changes.

A transition model trained on random exploration predicts some atoms changing where no step of its
data ever changed them: on the 200-trajectory Cooking data both Ours and DAF predict that placing
the raw food in the bowl cooks it (p(Cooked) 0.92-0.97), though Cooked(food) became true in 65 of
12,000 steps, every one a place on the pan (63) or the stove (2), and the representation reads the
real frame after that place as raw (p 0.0 in 2 of 3 episodes, benchmarks/goal_atoms_diag.py). The
search, which looks for the goal among the model's predictions, finds exactly those errors.

The data says what a step can change. For every skill, target name and atom (in
:func:`~.symbolic.flatten` order over the planner's names), the steps of that (skill, target) in
which the atom's ground-truth value differs before and after are counted, with the steps
attempted. With ``SamplerConfig.effects`` an atom that at most ``MAX_RATE`` of the steps of a
(skill, target) with at least ``MIN_ATTEMPTS`` attempts changed keeps its value in the parent node
(its logit is copied) when the model expands that (skill, target); a (skill, target) the data
hardly tried may change anything (the data does not know). A rate, as for the frame axioms
(plan/frame.py), rather than "never": on the 300-per-layout Cooking data a place in the bowl
changed Cooked(food) in 2 of its 823 steps, a place on the pan in 110 of 809 -- rare side effects
of the physics against the skill's effect. Nothing here names a task, an object, a predicate or a
skill: a new task spec gets its own table from its own data.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator, Sequence

import numpy as np
import torch

from ..data.schema import NOT_VISIBLE, SKILLS
from ..errors import UserError
from .symbolic import flatten

MIN_ATTEMPTS = 20
MAX_RATE = 0.01


def flat_labels(unary: np.ndarray, binary: np.ndarray, order: Sequence[int]) -> np.ndarray:
    """unary (T, N, U), binary (T, N, N, B) labels (1 true), ``order`` (n,) slots of the planner's
    names -> (T, A) bool in :func:`~.symbolic.flatten` order."""
    idx = np.asarray(order)
    u, b = torch.from_numpy(unary[:, idx]), torch.from_numpy(binary[:, idx][:, :, idx])
    return flatten(u, b, len(idx)).numpy() == 1


@dataclass(frozen=True)
class Effects:
    """changed (S, n, A) int: steps of (skill, target) that changed each atom; attempts (S, n) int."""

    changed: np.ndarray
    attempts: np.ndarray

    def may_change(self) -> np.ndarray:
        """(S * n, A) bool, rows skill-major like the sampler's groups: may the (skill, target) change
        the atom (see the module docstring)."""
        S, n, A = self.changed.shape
        known = self.attempts >= MIN_ATTEMPTS
        often = self.changed > MAX_RATE * self.attempts[..., None]
        return (often | ~known[..., None]).reshape(S * n, A)


def trajectory_atoms(root: Path, names: Sequence[str]) -> Iterator[tuple[Any, list[int], np.ndarray]]:
    """Every trajectory of an exploration dataset that has all ``names``: (its HDF5 group, the data
    slot of each name, its ground-truth atoms (T + 1, A) in :func:`~.symbolic.flatten` order)."""
    from ..data.reader import decode, open_dataset
    ds = open_dataset(Path(root), "explore", verify=False)
    for rec in ds.records():
        with ds.open(rec) as h5:
            for i in range(rec["start"], rec["stop"]):
                g = h5[f"traj_{i}"]
                data_names = decode(g["objects/names"][()])
                if not set(names) <= set(data_names):
                    continue
                order = [data_names.index(nm) for nm in names]
                yield g, order, flat_labels(g["labels/unary"][()], g["labels/binary"][()], order)


def fit(root: Path, names: Sequence[str]) -> Effects:
    """Count, over an exploration dataset, the atoms each (skill, target name) changed; ``names`` are
    the planner's (the task's roles, then its fixtures). A name the data lacks is never a target."""
    from ..data.reader import decode
    from ..symbols import BINARY, UNARY
    n = len(names)
    A = n * len(UNARY) + n * (n - 1) * len(BINARY)
    changed = np.zeros((len(SKILLS), n, A), dtype=np.int64)
    attempts = np.zeros((len(SKILLS), n), dtype=np.int64)
    for g, order, atoms in trajectory_atoms(root, names):
        where = {slot: k for k, slot in enumerate(order)}
        delta = atoms[1:] != atoms[:-1]
        reasons = decode(g["reason"][()])
        for t, (s, tg) in enumerate(zip(g["actions/skill"][()], g["actions/target"][()])):
            if reasons[t] == NOT_VISIBLE or int(tg) not in where:
                continue
            k = where[int(tg)]
            attempts[int(s), k] += 1
            changed[int(s), k] += delta[t]
    if attempts.sum() == 0:
        raise UserError(f"exploration dataset {root} has no attempted skill on the names {', '.join(names)}")
    return Effects(changed, attempts)
