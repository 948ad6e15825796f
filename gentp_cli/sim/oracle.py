"""The ground-truth plan of a task spec, with pixels chosen from the true masks.

``gentp bench oracle`` runs it to show that the low level (skills, physics, effects) can solve
every task, so that it is not what limits a learned planner.
"""

from __future__ import annotations

import numpy as np

from .. import symbols
from .camera import Frame, depth_points, project
from .state import gather_state

EDGE_MARGIN = 0.03      # m: keep drop points this far inside the drop region
FLOOR_BAND = 0.03       # m: drop-region pixels must see a surface this close to its floor
FINGER_ROOM = 0.03      # m: room left beside a placed object for the fingers to grasp it again
RIM_BAND = 0.01         # m below a container's highest visible point that counts as its rim


def _nearest_mask_pixel(mask: np.ndarray, rc: np.ndarray) -> tuple[int, int] | None:
    rows, cols = np.nonzero(mask)
    if len(rows) == 0:
        return None
    i = int(np.argmin((rows - rc[0]) ** 2 + (cols - rc[1]) ** 2))
    return int(rows[i]), int(cols[i])


def pick_pixel(env, frame: Frame, role: str) -> tuple[int, int] | None:
    """The pixel of ``role`` to grasp: its grasp point if the instance has one; for an open
    container (a cavity) the pixel of its rim (within ``RIM_BAND`` of its highest visible point)
    nearest the hand's home; else the mask pixel whose surface point is closest (xy) to the
    object's centre (a grasp at a bowl's centre closes on its floor and is blocked)."""
    mask = frame.masks.get(role)
    if mask is None or not mask.any():
        return None
    inst = env.assignment.get(role)
    body = gather_state(env).bodies[role]
    if inst is not None and inst.grasp_point is not None:
        from transforms3d.quaternions import quat2mat
        a = env.actors[role]
        R = quat2mat(a.pose.q[0].cpu().numpy().astype(float))
        world = R @ np.asarray(inst.grasp_point) + a.pose.p[0].cpu().numpy()
        return _nearest_mask_pixel(mask, project(world[None], frame.K, frame.extrinsic)[0])
    pix, pts = depth_points(frame, mask)
    if body.cavity is not None:                 # a bowl: the fingers close on its wall, not its floor
        rim = np.nonzero(pts[:, 2] > pts[:, 2].max() - RIM_BAND)[0]
        home = np.asarray(env.home_tcp)[:2]
        i = int(rim[np.argmin(np.linalg.norm(pts[rim, :2] - home, axis=1))])
        return int(pix[i, 0]), int(pix[i, 1])
    centre = np.asarray(body.box.centre)
    i = int(np.argmin(np.linalg.norm(pts[:, :2] - centre[:2], axis=1)))
    return int(pix[i, 0]), int(pix[i, 1])


def drop_region(body: symbols.Body) -> symbols.Box:
    """Where a placed object should land on ``body``: cavity floor, support plate or top."""
    if body.cavity is not None:
        return body.cavity
    if body.support is not None:
        return body.support
    return body.box


def _held_half_extents(env, point: np.ndarray) -> np.ndarray:
    """World x/y half extents the held object will have when set down at ``point``.

    The skills grasp across an object's narrow side, so it lies along the fingers; the fingers
    keep their yaw on a straight-down approach and turn toward the robot on a side approach.
    """
    if env.held is None:
        return np.array([EDGE_MARGIN, EDGE_MARGIN])
    from .clearance import column_free, fixture_boxes
    from .motion import tcp
    ext = env.assignment[env.held].extents
    narrow, long = sorted(ext[:2])
    _, R = tcp(env)
    fingers = R[:2, 1]
    if not column_free(fixture_boxes(env), point[:2], point[2] + 0.06, 0.5, margin=0.0):
        base = env.agent.robot.pose.p[0, :2].cpu().numpy().astype(float)
        fingers = (base - point[:2]) / np.linalg.norm(base - point[:2])
    fingers = fingers / np.linalg.norm(fingers)
    across = np.array([-fingers[1], fingers[0]])
    return 0.5 * (np.abs(fingers) * (narrow + 2 * FINGER_ROOM) + np.abs(across) * long) + 0.022


def drop_pixel(env, frame: Frame, target: str) -> tuple[int, int] | None:
    """A pixel on ``target``'s drop region, clear of other objects there and of its edges, and
    among those the one nearest the robot (the easiest to reach)."""
    state = gather_state(env)
    body = state.bodies[target]
    region = drop_region(body)
    floor = region.lo[2] if body.cavity is not None else region.hi[2]
    pix, pts = depth_points(frame, frame.masks.get(target, np.zeros(frame.shape, bool)))
    if len(pix) == 0:
        return None
    lo, hi = np.asarray(region.lo[:2]), np.asarray(region.hi[:2])
    room = np.minimum(pts[:, :2] - lo, hi - pts[:, :2])                      # (N, 2) to the x/y edges
    half = _held_half_extents(env, np.asarray(body.box.centre))
    edge = (room - half).min(1)
    ok = (edge > 0) & (np.abs(pts[:, 2] - floor) < FLOOR_BAND)
    if not ok.any():
        ok = room.min(1) > 0
    if not ok.any():
        return None
    others = [np.asarray(b.box.centre[:2]) for n, b in state.bodies.items()
              if b.kind == "object" and n not in (target, env.held)
              and symbols.holds(state, "OnTop", (n, target))]
    clear = np.full(len(pts), 0.3)
    for o in others:
        clear = np.minimum(clear, np.linalg.norm(pts[:, :2] - o, axis=1))
    base = env.agent.robot.pose.p[0, :2].cpu().numpy().astype(float)
    reach = np.linalg.norm(pts[:, :2] - base, axis=1)
    score = np.where(ok, np.minimum(clear, 0.15) + np.minimum(edge, 0.04) - 0.25 * reach, -10.0)
    i = int(np.argmax(score))
    return int(pix[i, 0]), int(pix[i, 1])


def pour_pixel(env, frame: Frame, target: str) -> tuple[int, int] | None:
    """The pixel of ``target``'s drop region (its floor when visible) nearest the region's centre."""
    body = gather_state(env).bodies[target]
    region = drop_region(body)
    floor = region.lo[2] if body.cavity is not None else region.hi[2]
    pix, pts = depth_points(frame, frame.masks.get(target, np.zeros(frame.shape, bool)))
    if len(pix) == 0:
        return None
    dist = np.linalg.norm(pts[:, :2] - np.asarray(region.centre[:2]), axis=1)
    dist = dist + np.where(np.abs(pts[:, 2] - floor) < FLOOR_BAND, 0.0, 1.0)
    i = int(np.argmin(dist))
    return int(pix[i, 0]), int(pix[i, 1])


def oracle_pixel(env, frame: Frame, skill: str, target: str) -> tuple[int, int] | None:
    """The ground-truth pixel for one oracle step."""
    if skill == "pick":
        return pick_pixel(env, frame, target)
    return pour_pixel(env, frame, target) if skill == "pour" else drop_pixel(env, frame, target)
