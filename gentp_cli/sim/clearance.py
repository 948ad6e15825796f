"""Approach paths that keep the arm out of the fixtures: straight down from the travel height
when the column above the target is free, else in from the side (e.g. into the microwave).

The travel height clears every fixture near the straight segment to the target, so a segment
that passes near the tall microwave lifts the hand over it; at a far target (the sink's or the
stove's far half) the arm cannot reach that height. :func:`lower_route` then goes around: the
L-shaped route whose legs need lower heights."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .motion import down, nearest_yaw, reachable

HAND_MARGIN = 0.11        # m: half length of the hand plus clearance
ENTRY_STEP = 0.02
ENTRY_MAX = 0.6
#: rad: a side entry's hand yaw turns the fingers across the entry direction d (0: along d). Along
#: d, the open hand going back out dragged the released object with its inner finger (off the
#: microwave's floor onto the counter); across d the fingers slide past its sides
#: (``benchmarks/cavity_place_bench.py``).
SIDE_YAW = np.pi / 2


def fixture_boxes(env) -> list[tuple[np.ndarray, np.ndarray]]:
    """World (lo, hi) of every box of every fixture except the counter."""
    out = []
    for name, actor in env.fixtures.items():
        if name == "counter":
            continue
        t = actor.pose.p[0].cpu().numpy().astype(float)
        for part in env.fixture_geoms[name].parts:
            c, h = np.asarray(part.center) + t, np.asarray(part.half)
            out.append((c - h, c + h))
    return out


def column_free(boxes, xy: np.ndarray, z_lo: float, z_hi: float, margin: float = HAND_MARGIN) -> bool:
    """No fixture box within ``margin`` of the vertical segment at ``xy`` from z_lo to z_hi."""
    for lo, hi in boxes:
        if (lo[0] - margin < xy[0] < hi[0] + margin and lo[1] - margin < xy[1] < hi[1] + margin
                and lo[2] < z_hi and hi[2] > z_lo):
            return False
    return True


TRAVEL_MIN, TRAVEL_MAX = 0.22, 0.58   # m: bounds of the TCP's travel height
TRAVEL_CLEARANCE = 0.05               # m: gap kept above fixtures while travelling


def hanging(env) -> float:
    """How far below the TCP the lowest point of the hand or the held object is."""
    if env.held is None:
        return 0.01
    return max(0.01, tcp_z(env) - held_bottom(env))


def tcp_z(env) -> float:
    from .motion import tcp
    return float(tcp(env)[0][2])


def held_bottom(env) -> float:
    from .state import role_bodies
    return float(role_bodies(env)[env.held].box.lo[2])


def travel_height(env, a_xy: np.ndarray, b_xy: np.ndarray) -> float:
    """TCP height that carries the hand (and what it holds) over every fixture near the segment."""
    margin = 0.06 + held_radius(env)
    top = 0.0
    for lo, hi in fixture_boxes(env):
        for t in np.linspace(0.0, 1.0, 25):
            xy = a_xy + (b_xy - a_xy) * t
            if lo[0] - margin < xy[0] < hi[0] + margin and lo[1] - margin < xy[1] < hi[1] + margin:
                top = max(top, float(hi[2]))
                break
    return float(np.clip(top + hanging(env) + TRAVEL_CLEARANCE, TRAVEL_MIN, TRAVEL_MAX))


def held_radius(env) -> float:
    """Half the diagonal of the held object's horizontal extents (0 when nothing is held)."""
    if env.held is None:
        return 0.0
    ext = env.assignment[env.held].extents
    return 0.5 * float(np.hypot(ext[0], ext[1]))


class Approach(NamedTuple):
    """Waypoints (TCP position, rotation) to the release pose and back out; ``side``: the column
    above the release is covered (e.g. the microwave's cavity), so the last leg goes in from the side."""

    waypoints: list[tuple[np.ndarray, np.ndarray]]
    back: list[tuple[np.ndarray, np.ndarray]]
    side: bool


def approach_waypoints(env, point: np.ndarray, offset: np.ndarray, R: np.ndarray, gap: float) -> Approach:
    """The :class:`Approach` that sets the held object's bottom centre (``offset`` from the TCP,
    TCP frame) down ``gap`` above ``point``."""
    boxes = fixture_boxes(env)
    from .motion import tcp
    p0, _ = tcp(env)
    release_at = lambda Rot: np.asarray(point) + np.array([0.0, 0.0, gap]) - Rot @ offset
    release = release_at(R)
    safe_z = travel_height(env, p0[:2], release[:2])
    up0 = np.array([p0[0], p0[1], max(safe_z, p0[2])])
    if column_free(boxes, release[:2], release[2] + 0.04, safe_z, margin=0.0):
        route = reachable_route(env, [up0, np.array([release[0], release[1], safe_z])], p0, release[:2], R, safe_z)
        above = route[-1]
        pre = np.array([release[0], release[1], min(above[2], release[2] + 0.08)])
        return Approach([(p, R) for p in route] + [(pre, R), (release, R)], [(above, R)], False)
    base = env.agent.robot.pose.p[0, :2].cpu().numpy().astype(float)
    d = base - release[:2]
    d /= np.linalg.norm(d)
    yaw = float(np.arctan2(d[0], -d[1])) + SIDE_YAW
    Rs = down(nearest_yaw(yaw, R)) if np.allclose(R[:, 2], [0, 0, -1], atol=0.2) else R
    release = release_at(Rs)
    reach = max(HAND_MARGIN, float(np.linalg.norm((Rs @ offset)[:2])) + held_radius(env) + 0.01)
    for k in np.arange(ENTRY_STEP, ENTRY_MAX, ENTRY_STEP):
        entry_xy = release[:2] + d * k
        if column_free(boxes, entry_xy, release[2] + 0.04, safe_z, margin=reach):
            entry = np.array([entry_xy[0], entry_xy[1], release[2]])
            top = np.array([entry_xy[0], entry_xy[1], safe_z])
            return Approach([(up0, R), (top, Rs), (entry, Rs), (release, Rs)], [(entry, Rs), (top, Rs)], True)
    return Approach([(up0, R), (release, R)], [], True)


def reachable_route(env, route: list[np.ndarray], start: np.ndarray, xy: np.ndarray, R: np.ndarray,
                    height: float) -> list[np.ndarray]:
    """``route`` (the straight one, at ``height``) when the arm reaches its every point with ``R``,
    else the :func:`lower_route` from ``start`` to above ``xy`` if there is one, else ``route``."""
    if all(reachable(env, p, R) for p in route):
        return route
    return lower_route(env, start, xy, R, height) or route


def lower_route(env, start: np.ndarray, xy: np.ndarray, R: np.ndarray, height: float) -> list[np.ndarray] | None:
    """TCP positions from ``start`` (3,) to straight above ``xy`` (2,) along an L-shaped route (x
    first or y first) whose legs' travel heights stay below ``height`` (the straight segment's) and
    whose every point the arm reaches with rotation ``R``: of the two, the lower; None when neither.
    The route lifts at ``start`` to the first leg's height, changes height at the corner (where the
    second leg's height clears every fixture near it) and ends above ``xy`` at the second's."""
    start, xy = np.asarray(start, dtype=float), np.asarray(xy[:2], dtype=float)
    best: tuple[float, list[np.ndarray]] | None = None
    for corner in (np.array([start[0], xy[1]]), np.array([xy[0], start[1]])):
        h1 = max(travel_height(env, start[:2], corner), float(start[2]))
        h2 = travel_height(env, corner, xy)
        top = max(h1, h2)
        if top >= height or (best is not None and top >= best[0]):
            continue
        route = [np.array([start[0], start[1], h1]), np.array([*corner, h1]), np.array([*corner, h2]),
                 np.array([xy[0], xy[1], h2])]
        route = [p for i, p in enumerate(route) if i == 0 or not np.allclose(p, route[i - 1])]
        if all(reachable(env, p, R) for p in route):
            best = (top, route)
    return None if best is None else best[1]
