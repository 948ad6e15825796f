"""The ``region`` pixel choice: the middle of the surface patch that the most confident parameter lies on.

The ``central`` choice keeps, for a (skill, target) and a predicted state, the parameter nearest the
mean pixel of all those predicting that state. When they lie on two surfaces -- the microwave's roof
and its cavity floor, both predicted to put the towel Inside -- that mean falls between them, and the
parameter nearest it is on the edge between (the roof's front edge, 43 cm above the floor; the towel
fell off in 9 of 10 Cleaning trials, RESULTS.extra.md, fortieth session). ``region`` first splits the
rows of a state into patches linked in 3D -- two rows are neighbours when their world points lie within
``link`` times the (skill, target)'s median nearest-neighbour distance, so a depth step between
neighbouring pixels separates them -- then keeps the patch holding the most confident row (the
paper's choice) and, of it, the row nearest its mean pixel (robust to the map's coarseness, like
``central``). A state whose rows form one patch gets the ``central`` pixel.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

#: Neighbours lie within this many times the median nearest-neighbour distance of their (skill, target).
LINK = 2.0


def nearest_neighbour_scale(points: np.ndarray) -> float:
    """(P, 3) points (rows with a NaN ignored) -> the median distance from a point to its nearest
    other one (0.0 when fewer than two points are known)."""
    p = points[np.isfinite(points).all(axis=1)]
    if len(p) < 2:
        return 0.0
    d = np.linalg.norm(p[:, None] - p[None], axis=-1)
    np.fill_diagonal(d, np.inf)
    return float(np.median(d.min(axis=1)))


def linked_components(points: np.ndarray, radius: float) -> np.ndarray:
    """(P, 3) points -> (P,) component labels (each the smallest row index in its component): rows
    within ``radius`` of each other are linked, transitively (single linkage); a row with a NaN
    coordinate is alone."""
    n = len(points)
    known = np.isfinite(points).all(axis=1)
    d = np.linalg.norm(np.where(known[:, None], points, 0.0)[:, None] - np.where(known[:, None], points, 0.0)[None],
                       axis=-1)
    adj = (d <= radius) & known[:, None] & known[None]
    np.fill_diagonal(adj, True)
    labels = np.arange(n)
    while True:                                       # each pass spreads the smallest label one link
        nxt = np.where(adj, labels[None], n).min(axis=1)
        if np.array_equal(nxt, labels):
            return labels
        labels = nxt


def nearest_mean(pixels: np.ndarray) -> int:
    """(P, 2) pixels -> the index of the one nearest their mean (the first of ties)."""
    p = pixels.astype(np.float64)
    return int(((p - p.mean(axis=0)) ** 2).sum(axis=1).argmin())


def region_central_per_key(groups: np.ndarray, keys: Sequence[bytes], pixels: np.ndarray, points: np.ndarray,
                           scores: np.ndarray, link: float = LINK) -> list[int]:
    """Rows (P,) with group ids, state keys, pixels (P, 2), world points (P, 3) (NaN: unknown) and
    scores -> for every (group, key), in order of first appearance, the row nearest the mean pixel of
    the patch (rows of that key linked in 3D, :func:`linked_components`) holding its most confident
    row."""
    order: dict[tuple[int, bytes], list[int]] = {}
    for i, gk in enumerate(zip(groups.tolist(), keys)):
        order.setdefault(gk, []).append(i)
    radius: dict[int, float] = {}
    out = []
    for (g, _), rows in order.items():
        idx = np.asarray(rows)
        if len(idx) > 2:
            if g not in radius:
                radius[g] = link * nearest_neighbour_scale(points[groups == g])
            labels = linked_components(points[idx], radius[g])
            idx = idx[labels == labels[int(np.argmax(scores[idx]))]]
        out.append(int(idx[nearest_mean(pixels[idx])]))
    return out
