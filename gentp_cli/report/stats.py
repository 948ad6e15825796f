"""Paired success statistics: the exact two-sided sign test on the episodes two methods split."""

from __future__ import annotations

from math import comb


def sign_test(up: int, down: int) -> float:
    """Two-sided exact sign test of ``up`` vs ``down`` (ties dropped): the chance, when neither side
    is better, of a split at least as uneven. 1.0 when nothing split."""
    n = up + down
    if n == 0:
        return 1.0
    return min(1.0, 2 * sum(comb(n, i) for i in range(min(up, down) + 1)) / 2 ** n)
