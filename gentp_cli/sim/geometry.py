"""Geometric reasoning inside the skills: grasp yaw and height from the object's shape near the
chosen point, where the held object sits relative to the TCP, and the pouring pose."""

from __future__ import annotations

import numpy as np
from transforms3d.quaternions import quat2mat

from .motion import down, rot_axis, tcp
from .scene_objects import surface_points
from .state import object_cavity

NEIGHBOURHOOD = 0.045     # m: surface points this close (xy) to the grasp point shape the grasp
FINGER_REACH = 0.03       # m: how far below the top of the local shape the TCP goes
MIN_ABOVE_BOTTOM = 0.014  # m: TCP stays this far above the object's lowest local point
HAND_HALF = (0.105, 0.035)  # m: half size of the Panda hand along / across the finger axis
MAX_OPENING = 0.078         # m: widest the fingers open
POUR_HEIGHT = 0.11        # m: container floor above the target point while pouring
RIM_OVER = 0.3            # container centre this many radii before the point while pouring (measured best)
POUR_ANGLE = 2.0          # rad: tilt


def _world_points(env, role: str) -> np.ndarray:
    actor = env.actors[role]
    R = quat2mat(actor.pose.q[0].cpu().numpy().astype(float))
    return surface_points(env.assignment[role]) @ R.T + actor.pose.p[0].cpu().numpy().astype(float)


def _wrap_half_pi(a: float) -> float:
    return float((a + np.pi / 2) % np.pi - np.pi / 2)


def _hand_boxes(p: np.ndarray, yaw: float, opening: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """Conservative world AABBs of the open hand and fingers with the TCP at ``p``."""
    f = np.array([np.sin(yaw), -np.cos(yaw)])          # finger (closing) axis, see motion.down
    a = np.array([np.cos(yaw), np.sin(yaw)])
    def box(centre_xy, half_f, half_a, z0, z1):
        h = np.abs(f) * half_f + np.abs(a) * half_a
        return (np.array([*(centre_xy - h), z0]), np.array([*(centre_xy + h), z1]))
    out = [box(p[:2], HAND_HALF[0], HAND_HALF[1], p[2] + 0.05, p[2] + 0.14)]
    for s in (-1, 1):
        out.append(box(p[:2] + s * f * (opening / 2 + 0.012), 0.014, 0.012, p[2] - 0.005, p[2] + 0.05))
    return out


def _overlap(a, b) -> bool:
    return bool(np.all(a[0] < b[1]) and np.all(b[0] < a[1]))


def _obstacles(env, target: str) -> list[tuple[np.ndarray, np.ndarray]]:
    from .clearance import fixture_boxes
    from .state import role_bodies
    boxes = [(np.asarray(b.box.lo), np.asarray(b.box.hi)) for n, b in role_bodies(env).items() if n != target]
    return boxes + fixture_boxes(env)


def grasp_candidates(env, point: np.ndarray, target: str | None, limit: int = 3) -> list[tuple[np.ndarray, float]]:
    """Up to ``limit`` (TCP position, yaw) top-down grasps at ``point`` on ``target``, best first.

    The fingers close across the local shape's narrow axis (PCA of nearby surface points),
    centred between the fingers, turned as little as possible from that axis to keep the hand
    clear of neighbours and fixture walls; the TCP goes down to just below the local top but
    stays above the local bottom.
    """
    if target not in env.actors:
        return [(np.array([point[0], point[1], point[2] + 0.015]), 0.0)]
    pts = _world_points(env, target)
    near = pts[np.linalg.norm(pts[:, :2] - point[:2], axis=1) < NEIGHBOURHOOD]
    if len(near) < 12:
        near = pts
    xy = near[:, :2] - near[:, :2].mean(0)
    _, evecs = np.linalg.eigh(xy.T @ xy)
    base_yaw = float(np.arctan2(evecs[1, 1], evecs[0, 1]))
    z = max(near[:, 2].min() + MIN_ABOVE_BOTTOM, near[:, 2].max() - FINGER_REACH)
    grasp = np.array([point[0], point[1], z])
    obstacles = _obstacles(env, target)
    free, blocked = [], []
    for dyaw in sorted(np.deg2rad(np.arange(-90, 91, 15)), key=abs):
        yaw = base_yaw + dyaw
        f = np.array([np.sin(yaw), -np.cos(yaw)])
        along = near[:, :2] @ f
        if float(np.ptp(along)) > MAX_OPENING - 0.008:
            continue
        centred = grasp.copy()
        centred[:2] += f * (0.5 * (along.min() + along.max()) - float(point[:2] @ f))   # centre between the fingers
        hit = any(_overlap(h, o) for h in _hand_boxes(centred, yaw, MAX_OPENING) for o in obstacles)
        (blocked if hit else free).append((centred, _wrap_half_pi(yaw)))
    out = (free + blocked)[:limit]
    return out or [(grasp, _wrap_half_pi(base_yaw))]


def held_offset(env) -> np.ndarray:
    """Bottom centre of the held object's box relative to the TCP, in the TCP frame (3,)."""
    pts = _world_points(env, env.held)
    p, R = tcp(env)
    bottom = np.array([*(pts[:, :2].min(0) + pts[:, :2].max(0)) / 2, pts[:, 2].min()])
    return R.T @ (bottom - p)


def pour_plans(env, point: np.ndarray, target: str | None = None) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]] | None:
    """(TCP position, level rotation, tilted rotation) pairs that empty the held container over
    ``point`` (tilting to one side, then to the other); None when it is not a container."""
    inst = env.assignment[env.held]
    cav = object_cavity(inst.category, inst.extents)
    if cav is None:
        return None
    actor = env.actors[env.held]
    Ro = quat2mat(actor.pose.q[0].cpu().numpy().astype(float))
    centre = Ro @ ((cav[0] + cav[1]) / 2 * np.array([1, 1, 0])) + actor.pose.p[0].cpu().numpy().astype(float)
    p, R = tcp(env)
    axis = centre - p
    axis[2] = 0.0
    if np.linalg.norm(axis) < 0.03:          # held at its centre: tilt about the gripper's x axis
        axis = R[:, 0].copy()
        axis[2] = 0.0
    axis /= np.linalg.norm(axis)
    side = np.cross(axis, [0.0, 0.0, 1.0])   # the rim that goes down when tilting +POUR_ANGLE
    radius = 0.5 * float(cav[1][0] - cav[0][0])
    floor = float(actor.pose.p[0, 2])
    lift = point[2] + POUR_HEIGHT - floor
    if target is not None:                   # keep the lowering rim above what is poured into
        from .state import gather_state
        bodies = gather_state(env).bodies
        if target in bodies:
            top = bodies[target].box.hi[2]
            axis_h = p[2] - floor
            outer = 0.5 * min(inst.extents[0], inst.extents[1])   # the rim swings this far below the axis
            lift = max(lift, top + outer - axis_h + 0.03 - floor)
    plans = []
    for sign in (1.0, -1.0):
        over = np.array([point[0], point[1], 0.0]) + (p - centre) * np.array([1, 1, 0]) - sign * side * radius * RIM_OVER
        over[2] = p[2] + lift
        plans.append((over, R, rot_axis(axis, sign * POUR_ANGLE) @ R))
    return plans
