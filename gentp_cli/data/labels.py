"""Predicate labels as dense arrays, and their recomputation from stored poses.

Dense form (``N`` name slots, empty names padded at the end):
``unary`` (N, U) int8 and ``binary`` (N, N, B) int8 with 1 = true, 0 = false, -1 = not an atom
(an empty slot, or x = y). ``U``/``B`` follow :data:`gentp_cli.symbols.UNARY` / ``BINARY``.

:func:`recompute` rebuilds the symbolic scene of a stored sample from its poses (object boxes
from the instances' convex parts, fixture boxes from the fixture geometry), its stored flags,
contacts and held object, and evaluates :func:`gentp_cli.symbols.evaluate` on it: a check that
the stored labels are what the predicates say about the stored poses.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from .. import symbols
from ..symbols import BINARY, UNARY


def dense_labels(truth: Mapping[str, bool], names: Sequence[str], n_slots: int) -> tuple[np.ndarray, np.ndarray]:
    """``symbols.evaluate`` output over ``names`` -> (unary (n, U), binary (n, n, B)) int8."""
    unary = np.full((n_slots, len(UNARY)), -1, dtype=np.int8)
    binary = np.full((n_slots, n_slots, len(BINARY)), -1, dtype=np.int8)
    for i, a in enumerate(names):
        for u, p in enumerate(UNARY):
            unary[i, u] = truth[symbols.atom_key(p, (a,))]
        for j, b in enumerate(names):
            if i != j:
                for k, p in enumerate(BINARY):
                    binary[i, j, k] = truth[symbols.atom_key(p, (a, b))]
    return unary, binary


def truth_from_dense(unary: np.ndarray, binary: np.ndarray, names: Sequence[str]) -> dict[str, bool]:
    """Inverse of :func:`dense_labels`: atom key -> bool, in ``symbols.evaluate`` order."""
    out = {}
    for i, a in enumerate(names):
        for u, p in enumerate(UNARY):
            out[symbols.atom_key(p, (a,))] = bool(unary[i, u] == 1)
    for i, a in enumerate(names):
        for j, b in enumerate(names):
            if i != j:
                for k, p in enumerate(BINARY):
                    out[symbols.atom_key(p, (a, b))] = bool(binary[i, j, k] == 1)
    return out


def _world_box(points: np.ndarray) -> symbols.Box:
    return symbols.Box(tuple(map(float, points.min(0))), tuple(map(float, points.max(0))))


def _corners(lo, hi) -> np.ndarray:
    """(8, 3) corners of the box (lo, hi)."""
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


def _object_body(name: str, inst, pose: np.ndarray, flags: np.ndarray) -> symbols.Body:
    from transforms3d.quaternions import quat2mat

    from ..sim.scene_objects import hull_vertices
    from ..sim.state import object_cavity
    R, p = quat2mat(pose[3:].astype(np.float64)), pose[:3].astype(np.float64)
    cav = object_cavity(inst.category, inst.extents)
    cavity = _world_box(_corners(*cav) @ R.T + p) if cav is not None else None
    return symbols.Body(name=name, box=_world_box(hull_vertices(inst) @ R.T + p), kind="object", cavity=cavity,
                        cooked=bool(flags[0]), soaked=bool(flags[1]))


def _fixture_body(name: str, pose: np.ndarray) -> symbols.Body:
    from ..sim.fixtures import fixture_geometry
    geom, p = fixture_geometry(name), pose[:3].astype(np.float64)
    pts = np.concatenate([_corners(np.subtract(q.center, q.half), np.add(q.center, q.half)) for q in geom.parts])

    def shift(box):
        return None if box is None else symbols.Box(tuple(map(float, np.add(box[0], p))),
                                                    tuple(map(float, np.add(box[1], p))))
    return symbols.Body(name=name, box=_world_box(pts + p), kind="fixture", cavity=shift(geom.cavity),
                        support=shift(geom.support))


def state_from_sample(sample: Mapping, library) -> symbols.SceneState:
    """The symbolic scene of a reader sample, rebuilt from its poses, flags, contacts and held slot."""
    names = list(sample["names"])
    bodies = {}
    for i, name in enumerate(names):
        if sample["categories"][i] == "fixture":
            bodies[name] = _fixture_body(name, sample["poses"][i])
        else:
            bodies[name] = _object_body(name, library.instance(sample["instances"][i]), sample["poses"][i],
                                        sample["flags"][i])
    contacts = sample["contacts"]
    pairs = {frozenset((names[i], names[j])) for i in range(len(names)) for j in range(i + 1, len(names))
             if contacts[i, j]}
    held = int(sample["held"])
    return symbols.SceneState(bodies=bodies, contacts=frozenset(pairs), held=names[held] if held >= 0 else None)


def recompute(sample: Mapping, library) -> tuple[np.ndarray, np.ndarray]:
    """(unary, binary) labels of a reader sample recomputed from its stored poses."""
    names = list(sample["names"])
    truth = symbols.evaluate(state_from_sample(sample, library), names)
    return dense_labels(truth, names, len(names))
