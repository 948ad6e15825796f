"""Initial poses of the role objects, drawn from a layout's regions (pure numpy)."""

from __future__ import annotations

import math

import numpy as np

from .fixtures import FixtureGeometry, roof
from .spec import Layout, TaskSpec

CLEARANCE = 0.004     # drop height above the supporting surface
CONTAINER_FLOOR = 0.012  # height of a bowl's or pan's inner floor above its bottom (approx.)
MAX_TRIES = 60


def surface_height(geom: FixtureGeometry, top: bool = False) -> float:
    """Height (fixture frame) an object placed on this fixture rests at (``top``: on the roof over
    its cavity; ValueError for a fixture without one)."""
    if top:
        face = roof(geom)
        if face is None:
            raise ValueError(f"{geom.name} has no roof to put an object on")
        return face[1][2]
    if geom.cavity is not None:
        return geom.cavity[0][2]
    if geom.support is not None:
        return geom.support[1][2]
    return max(p.center[2] + p.half[2] for p in geom.parts)


def yaw_quat(yaw: float) -> tuple[float, float, float, float]:
    """Rotation about +z as a (w, x, y, z) quaternion."""
    return (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))


def _order(layout: Layout) -> list[str]:
    """Roles sorted so that a role placed on another role comes after it."""
    done: list[str] = []
    pending = list(layout.place)
    while pending:
        for role in list(pending):
            base = layout.place[role].on
            if base not in layout.place or base in done:
                done.append(role)
                pending.remove(role)
    return done


def _clear_of_fixtures(x: float, y: float, radius: float, layout: Layout, geoms: dict[str, FixtureGeometry]) -> bool:
    """Whether a footprint circle on the counter stays off every fixture's footprint."""
    for name, (fx, fy) in layout.fixtures.items():
        lo = np.min([np.subtract(p.center, p.half) for p in geoms[name].parts], axis=0)
        hi = np.max([np.add(p.center, p.half) for p in geoms[name].parts], axis=0)
        if fx + lo[0] - radius < x < fx + hi[0] + radius and fy + lo[1] - radius < y < fy + hi[1] + radius:
            return False
    return True


def sample_layout(spec: TaskSpec, layout: Layout, assignment: dict, geoms: dict[str, FixtureGeometry],
                  rng: np.random.Generator) -> dict[str, tuple[list[float], list[float]]]:
    """Role -> (position, wxyz quaternion) for the episode, objects not overlapping on one base."""
    poses: dict[str, tuple[list[float], list[float]]] = {}
    footprints: dict[str, tuple[float, float, float]] = {}   # role -> (x, y, radius)
    for role in _order(layout):
        pl = layout.place[role]
        ext = assignment[role].extents
        radius = 0.5 * math.hypot(ext[0], ext[1]) * 0.8
        if pl.on in poses:                      # on (or in) another role
            bx, by, bz = poses[pl.on][0]
            base = assignment[pl.on]
            z0 = bz + (CONTAINER_FLOOR if base.category in ("bowl", "pan") else base.extents[2])
        else:
            bx, by = (0.0, 0.0) if pl.on == "counter" else layout.fixtures[pl.on]
            z0 = surface_height(geoms[pl.on], pl.top)
        ax, ay = pl.at or (0.0, 0.0)
        for _ in range(MAX_TRIES):
            x = bx + ax + rng.uniform(*pl.region[0])
            y = by + ay + rng.uniform(*pl.region[1])
            clear_of_objects = all(math.hypot(x - ox, y - oy) > radius + orad
                                   for other, (ox, oy, orad) in footprints.items() if layout.place[other].on == pl.on)
            if clear_of_objects and (pl.on != "counter" or _clear_of_fixtures(x, y, radius, layout, geoms)):
                break
        yaw = rng.uniform(*pl.yaw)
        poses[role] = ([float(x), float(y), float(z0 + CLEARANCE)], list(yaw_quat(float(yaw))))
        footprints[role] = (x, y, radius)
    return poses
