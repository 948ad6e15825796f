"""Gather the symbolic scene (boxes, cavities, contacts, flags, held object) from the simulator.

The predicates themselves are pure functions in :mod:`gentp_cli.symbols`; this module only
reads poses and contacts.
"""

from __future__ import annotations

import numpy as np
from transforms3d.quaternions import quat2mat

from .. import symbols

CONTACT_SEPARATION = 0.003   # m: contact points closer than this count as touching
CONTAINERS = ("bowl", "pan")  # object categories with a cavity
CAVITY_FRACTION = 0.38        # cavity half width as a fraction of the body diameter


def _pose_matrix(actor) -> tuple[np.ndarray, np.ndarray]:
    p = actor.pose.p[0].cpu().numpy().astype(np.float64)
    q = actor.pose.q[0].cpu().numpy().astype(np.float64)
    return quat2mat(q), p


def _box(points: np.ndarray) -> symbols.Box:
    return symbols.Box(tuple(map(float, points.min(0))), tuple(map(float, points.max(0))))


def _corners(lo, hi) -> np.ndarray:
    lo, hi = np.asarray(lo), np.asarray(hi)
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


def object_cavity(category: str, extents) -> tuple[np.ndarray, np.ndarray] | None:
    """The open interior (object frame) of a container (bowl or pan) of these extents, else None.

    Round bodies are as wide in y as their diameter; a handle only extends along +x, so the
    cavity axis sits at x = (extents_y - extents_x) / 2 (see ``objects.body_centre``).
    """
    if category not in CONTAINERS:
        return None
    ex, ey, ez = extents
    cx = (ey - ex) / 2.0 if ex > ey else 0.0
    r = CAVITY_FRACTION * min(ex, ey)
    return np.array([cx - r, -r, 0.008]), np.array([cx + r, r, ez])


def role_bodies(env) -> dict[str, symbols.Body]:
    """A Body for every role object, from its convex parts and pose."""
    out = {}
    for role, actor in env.actors.items():
        R, p = _pose_matrix(actor)
        inst = env.assignment[role]
        cav = object_cavity(inst.category, inst.extents)
        cavity = _box(_corners(*cav) @ R.T + p) if cav is not None else None
        flags = env.flags.get(role, {})
        out[role] = symbols.Body(name=role, box=_box(env.local_hulls[role] @ R.T + p), kind="object",
                                 cavity=cavity, cooked=flags.get("cooked", False), soaked=flags.get("soaked", False))
    return out


def fixture_bodies(env) -> dict[str, symbols.Body]:
    """A Body for every fixture, from its boxes and its position on the counter."""
    out = {}
    for name, actor in env.fixtures.items():
        _, p = _pose_matrix(actor)
        geom = env.fixture_geoms[name]
        pts = np.concatenate([_corners(np.subtract(q.center, q.half), np.add(q.center, q.half)) for q in geom.parts])
        shift = lambda box: symbols.Box(tuple(map(float, np.add(box[0], p))), tuple(map(float, np.add(box[1], p))))
        out[name] = symbols.Body(name=name, box=_box(pts + p), kind="fixture",
                                 cavity=shift(geom.cavity) if geom.cavity else None,
                                 support=shift(geom.support) if geom.support else None)
    return out


def contacts(env) -> frozenset[frozenset[str]]:
    """Unordered pairs of names (roles, fixtures, ``robot``) that touch now."""
    names = {}
    for name, actor in {**env.actors, **env.fixtures}.items():
        names[id(actor._objs[0])] = name
    pairs = set()
    for c in env.scene.sub_scenes[0].get_contacts():
        a = names.get(id(c.bodies[0].entity), "robot")
        b = names.get(id(c.bodies[1].entity), "robot")
        if a == b or not any(pt.separation < CONTACT_SEPARATION for pt in c.points):
            continue
        pairs.add(frozenset((a, b)))
    return frozenset(pairs)


def fixture_supports(bodies: dict[str, symbols.Body]) -> set[frozenset[str]]:
    """(fixture, counter) pairs for fixtures standing on the counter: kinematic bodies report
    no contacts with each other, so physics cannot say that they touch."""
    counter = bodies.get("counter")
    if counter is None:
        return set()
    return {frozenset((n, "counter")) for n, b in bodies.items()
            if b.kind == "fixture" and n != "counter" and abs(b.box.lo[2] - counter.box.hi[2]) < 1e-3}


def gather_state(env) -> symbols.SceneState:
    """The whole symbolic scene of ``env`` right now."""
    bodies = {**role_bodies(env), **fixture_bodies(env)}
    return symbols.SceneState(bodies=bodies, contacts=contacts(env) | fixture_supports(bodies), held=env.held)
