"""Predicted symbols: logits -> truth vectors, state keys, confidences; goals as index masks.

The atoms of a task with ``n`` names (its roles, then its fixtures: the model's first ``n``
slots) are flattened in a fixed order: unary ``(n, U)`` row-major, then binary ``(n, n, Bn)``
row-major without the diagonal (an atom never relates a name to itself).

* truth of an atom: its logit > 0.
* confidence of a state: the geometric mean over **all** atoms of ``max(p, 1 - p)``
  (``exp(mean log)``), in (0.5, 1]. All atoms, not only the goal's, so that the best pixel of a
  predicted state (Alg. 1) is the one whose whole predicted state is most certain, and the same
  number does for every goal; the geometric mean keeps it independent of the number of atoms.
  A plan's confidence is the product of its steps' confidences (Alg. 2).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import torch

from ..symbols import BINARY, UNARY, Goal, atom_key


def atom_keys(names: Sequence[str]) -> list[str]:
    """The :func:`atom_key` of every flattened atom, in the order of :func:`flatten`."""
    n = len(names)
    keys = [atom_key(p, (a,)) for a in names for p in UNARY]
    keys += [atom_key(p, (names[i], names[j])) for i in range(n) for j in range(n) if i != j for p in BINARY]
    return keys


def atom_arguments(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The flattened atoms of n names (:func:`flatten` order) -> which names each atom takes, (A, n)
    bool, and its predicate, (A,) int into ``UNARY + BINARY``."""
    U, B = len(UNARY), len(BINARY)
    pairs = [(i, j) for i in range(n) for j in range(n) if i != j]
    A = n * U + len(pairs) * B
    args, pred = np.zeros((A, n), dtype=bool), np.zeros(A, dtype=np.int64)
    for i in range(n):
        args[i * U:(i + 1) * U, i] = True
        pred[i * U:(i + 1) * U] = np.arange(U)
    for q, (i, j) in enumerate(pairs):
        rows = slice(n * U + q * B, n * U + (q + 1) * B)
        args[rows, i] = args[rows, j] = True
        pred[rows] = U + np.arange(B)
    return args, pred


def atom_pairs(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The flattened atoms of n names (:func:`flatten` order) -> each binary atom's first and second
    name, (A,) int each (-1 for a unary atom)."""
    U, B = len(UNARY), len(BINARY)
    pairs = np.array([(i, j) for i in range(n) for j in range(n) if i != j], dtype=np.int64).reshape(-1, 2)
    first, second = np.full(n * U + len(pairs) * B, -1), np.full(n * U + len(pairs) * B, -1)
    first[n * U:], second[n * U:] = np.repeat(pairs[:, 0], B), np.repeat(pairs[:, 1], B)
    return first, second


def held_names_index(n: int) -> np.ndarray:
    """(n,) positions of the ``InHand`` atoms of n names in the :func:`flatten` order."""
    return np.arange(n) * len(UNARY) + UNARY.index("InHand")


def fixture_atoms(names: Sequence[str], n_roles: int) -> np.ndarray:
    """(A,) bool in :func:`flatten` order: the atoms whose arguments are all fixtures (the names
    after the first ``n_roles``), which no skill can change."""
    return ~atom_arguments(len(names))[0][:, :n_roles].any(axis=1)


def _offdiag(n: int) -> torch.Tensor:
    return ~torch.eye(n, dtype=torch.bool)


def flatten(unary: torch.Tensor, binary: torch.Tensor, n: int) -> torch.Tensor:
    """unary (B, K, U), binary (B, K, K, Bn) logits -> (B, A) logits of the first ``n`` slots' atoms."""
    B = unary.shape[0]
    u = unary[:, :n].reshape(B, -1)
    b = binary[:, :n, :n][:, _offdiag(n)].reshape(B, -1)
    return torch.cat([u, b], dim=1)


def truth_and_confidence(logits: torch.Tensor) -> tuple[np.ndarray, np.ndarray]:
    """(B, A) logits -> truth (B, A) bool and confidence (B,) (geometric mean of max(p, 1-p))."""
    conf = torch.exp(-torch.nn.functional.softplus(-logits.abs()).mean(dim=1))   # log max(p,1-p) = -softplus(-|l|)
    return (logits > 0).cpu().numpy(), conf.cpu().numpy().astype(np.float64)


@dataclass(frozen=True)
class GoalMask:
    """A goal as positions in the flattened atom vector and the required values."""

    index: np.ndarray
    value: np.ndarray

    @staticmethod
    def build(goal: Goal, names: Sequence[str]) -> "GoalMask":
        pos = {k: i for i, k in enumerate(atom_keys(names))}
        idx = np.array([pos[lit.key()] for lit in goal.literals], dtype=np.int64)
        return GoalMask(idx, np.array([lit.positive for lit in goal.literals], dtype=bool))

    def __call__(self, truth: np.ndarray) -> bool:
        """truth (A,) bool -> whether every literal holds."""
        return bool(np.all(truth[self.index] == self.value))

    def progress(self, truth: np.ndarray) -> int:
        """truth (A,) bool -> how many of the goal's literals hold."""
        return int(np.sum(truth[self.index] == self.value))


def state_key(truth: np.ndarray) -> bytes:
    """A hashable key of a predicted symbolic state (A,) bool."""
    return np.packbits(truth).tobytes()


def state_keys(truth: np.ndarray) -> list[bytes]:
    """Truth (P, A) bool -> the :func:`state_key` of every row."""
    return [row.tobytes() for row in np.packbits(truth, axis=1)]


def true_atoms(truth: np.ndarray, names: Sequence[str]) -> list[str]:
    """The keys of the atoms predicted true."""
    return [k for k, t in zip(atom_keys(names), truth) if t]
