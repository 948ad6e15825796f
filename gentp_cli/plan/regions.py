"""The ``region`` pixel choice: the middle of the surface patch that the most confident parameter lies on.

The ``central`` choice keeps, for a (skill, target) and a predicted state, the parameter nearest the
mean pixel of all those predicting that state. When they lie on two surfaces -- the microwave's roof
and its cavity floor, both predicted to put the towel Inside -- that mean falls between them, and the
parameter nearest it is on the edge between (the roof's front edge, 43 cm above the floor; the towel
fell off in 9 of 10 Cleaning trials, RESULTS.extra.md, fortieth session). ``region`` first splits a
(skill, target)'s rows -- of every state, so that they sample its surfaces densely -- into patches
linked in 3D: two rows are neighbours when their world points lie within ``link`` times the 90th
percentile of the distances from a row to its nearest other one -- a depth step between neighbouring
pixels separates them, while the gaps of randomly drawn parameters (DAF's) do not. Of a state's
rows it then keeps those on the patch of its most confident row (the paper's choice) and, of them,
the row nearest their mean pixel (robust to the map's coarseness, like ``central``). A state whose
rows lie on one patch gets the ``central`` pixel.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

#: Neighbours lie within this many times the 90th percentile nearest-neighbour distance of their (skill, target).
LINK = 2.0
QUANTILE = 0.9


def _squared_distances(points: np.ndarray) -> np.ndarray:
    """(P, 3) points -> (P, P) squared distances (inf on the diagonal and for a row with a NaN)."""
    known = np.isfinite(points).all(axis=1)
    p = np.where(known[:, None], points, 0.0)
    sq = (p * p).sum(axis=1)
    d = np.maximum(sq[:, None] + sq[None] - 2.0 * (p @ p.T), 0.0)
    d[~known] = np.inf
    d[:, ~known] = np.inf
    np.fill_diagonal(d, np.inf)
    return d


def _scale(d: np.ndarray, quantile: float) -> float:
    """(P, P) squared distances -> the ``quantile`` (nearest rank) of the nearest-neighbour distances."""
    nn = np.sort(d.min(axis=1))
    nn = nn[np.isfinite(nn)]
    return float(np.sqrt(nn[int(round(quantile * (len(nn) - 1)))])) if len(nn) else 0.0


def _components(d: np.ndarray, radius: float) -> np.ndarray:
    """(P, P) squared distances -> (P,) labels, each the smallest row index in its component."""
    reach = (d <= radius * radius).astype(np.float32)
    np.fill_diagonal(reach, 1.0)
    while True:                                     # transitive closure by repeated squaring
        nxt = (reach @ reach > 0).astype(np.float32)
        if np.array_equal(nxt, reach):
            return reach.argmax(axis=1)             # the first row each one reaches
        reach = nxt


def linked_components(points: np.ndarray, radius: float) -> np.ndarray:
    """(P, 3) points -> (P,) component labels (each the smallest row index in its component): rows
    within ``radius`` of each other are linked, transitively (single linkage); a row with a NaN
    coordinate is alone. By repeated squaring of the adjacency: log2 of the longest chain of links
    matrix products (P is a (skill, target)'s few dozen parameters)."""
    return _components(_squared_distances(points), radius)


def surface_patches(points: np.ndarray, link: float = LINK, quantile: float = QUANTILE) -> np.ndarray:
    """(P, 3) world points of one (skill, target)'s rows -> (P,) patch labels: linked within ``link``
    times the ``quantile`` nearest-neighbour distance."""
    d = _squared_distances(points)
    return _components(d, link * _scale(d, quantile))


def nearest_mean(pixels: np.ndarray) -> int:
    """(P, 2) pixels -> the index of the one nearest their mean (the first of ties)."""
    p = pixels.astype(np.float64)
    return int(((p - p.mean(axis=0)) ** 2).sum(axis=1).argmin())


def _cached_patches(points: np.ndarray, link: float, cache: dict[bytes, np.ndarray] | None) -> np.ndarray:
    """:func:`surface_patches` of (P, 3) ``points``, looked up in / added to ``cache`` when given."""
    if cache is None:
        return surface_patches(points, link)
    key = np.float64(link).tobytes() + np.ascontiguousarray(points, dtype=np.float64).tobytes()
    labels = cache.get(key)
    if labels is None:
        labels = cache[key] = surface_patches(points, link)
    return labels


def region_central_per_key(groups: np.ndarray, keys: Sequence[bytes], pixels: np.ndarray, points: np.ndarray,
                           scores: np.ndarray, link: float = LINK,
                           cache: dict[bytes, np.ndarray] | None = None) -> list[int]:
    """Rows (P,) with group ids, state keys, pixels (P, 2), world points (P, 3) (NaN: unknown) and
    scores -> for every (group, key), in order of first appearance, the row nearest the mean pixel of
    that key's rows on the patch (:func:`surface_patches` over the group's rows) of its most
    confident row with a known point (a key with none: of all its rows, as ``central``).

    ``cache`` (a group's points and ``link`` as bytes -> its patch labels, which depend on nothing
    else) reuses the patches of a group seen before: a (skill, target) is evaluated on the same cells,
    so the same points, at most nodes of a search (the sampler keeps one cache per frame)."""
    order: dict[tuple[int, bytes], list[int]] = {}
    for i, gk in enumerate(zip(groups.tolist(), keys)):
        order.setdefault(gk, []).append(i)
    patch = np.zeros(len(groups), dtype=np.int64)
    for g in np.unique(groups):
        rows = np.flatnonzero(groups == g)
        patch[rows] = _cached_patches(points[rows], link, cache)
    out = []
    for rows in order.values():
        idx = np.asarray(rows)
        seen = idx[np.isfinite(points[idx]).all(axis=1)]
        if len(seen):
            idx = seen[patch[seen] == patch[seen[int(np.argmax(scores[seen]))]]]
        out.append(int(idx[nearest_mean(pixels[idx])]))
    return out
