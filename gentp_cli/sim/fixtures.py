"""Kitchen fixtures built from boxes: a counter, a sink with a real basin, a stove with a burner,
a microwave with an open-front cavity and a low table.

Fixtures are static, so their collision geometry is the union of the same boxes that render
them: an exact convex decomposition of every concave fixture (basin, cavity). Geometry is in
the fixture frame: origin at the centre of the footprint on the counter top (z = 0), x toward
the far end of the counter, y to the robot's left.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Part:
    """One box: centre and half sizes in the fixture frame, and its colour."""

    center: Vec3
    half: Vec3
    color: tuple[float, float, float, float]


@dataclass(frozen=True)
class FixtureGeometry:
    """A fixture's boxes plus the regions the predicates need (fixture frame)."""

    name: str
    parts: tuple[Part, ...]
    cavity: tuple[Vec3, Vec3] | None = None      # open interior volume (lo, hi)
    support: tuple[Vec3, Vec3] | None = None     # distinct top surface (e.g. the burner plate)


STEEL = (0.62, 0.64, 0.68, 1.0)
BASIN = (0.45, 0.55, 0.65, 1.0)
DARK = (0.12, 0.12, 0.13, 1.0)
BURNER = (0.55, 0.12, 0.08, 1.0)
WHITE = (0.86, 0.86, 0.82, 1.0)
WOOD = (0.72, 0.55, 0.36, 1.0)
COUNTER = (0.80, 0.78, 0.72, 1.0)


def _walls(w: float, d: float, h: float, t: float, floor: float, color, open_side: str | None = None) -> list[Part]:
    """Four walls of a w x d footprint (x, y) of height h, thickness t, standing on a floor."""
    zc, zh = floor + (h - floor) / 2, (h - floor) / 2
    walls = {
        "+x": Part((w / 2 - t / 2, 0, zc), (t / 2, d / 2, zh), color),
        "-x": Part((-w / 2 + t / 2, 0, zc), (t / 2, d / 2, zh), color),
        "+y": Part((0, d / 2 - t / 2, zc), (w / 2 - t, t / 2, zh), color),
        "-y": Part((0, -d / 2 + t / 2, zc), (w / 2 - t, t / 2, zh), color),
    }
    return [p for side, p in walls.items() if side != open_side]


def counter() -> FixtureGeometry:
    """The counter slab whose top is the z = 0 plane everything else stands on."""
    return FixtureGeometry("counter", (Part((0.0, 0.0, -0.025), (0.55, 0.75, 0.025), COUNTER),))


def sink(w: float = 0.36, d: float = 0.30, h: float = 0.07, t: float = 0.015, floor: float = 0.02) -> FixtureGeometry:
    """A basin: a floor plate and four walls; its cavity is the space between them."""
    parts = [Part((0, 0, floor / 2), (w / 2, d / 2, floor / 2), BASIN)] + _walls(w, d, h, t, floor, STEEL)
    cavity = ((-w / 2 + t, -d / 2 + t, floor), (w / 2 - t, d / 2 - t, h))
    return FixtureGeometry("sink", tuple(parts), cavity=cavity)


def stove(w: float = 0.30, d: float = 0.26, h: float = 0.03, burner: float = 0.09) -> FixtureGeometry:
    """A low cooktop with a burner plate; the burner is the support region that cooks."""
    body = Part((0, 0, h / 2), (w / 2, d / 2, h / 2), DARK)
    plate = Part((0, 0, h + 0.0025), (burner, burner, 0.0025), BURNER)
    return FixtureGeometry("stove", (body, plate), support=((-burner, -burner, h), (burner, burner, h + 0.005)))


def microwave(w: float = 0.26, d: float = 0.34, h: float = 0.46, t: float = 0.02) -> FixtureGeometry:
    """A box with an open front (facing -x, toward the robot and the camera) and a cavity."""
    floor = Part((0, 0, t / 2), (w / 2, d / 2, t / 2), WHITE)
    roof = Part((0, 0, h - t / 2), (w / 2, d / 2, t / 2), WHITE)
    parts = [floor, roof] + _walls(w, d, h - t, t, t, WHITE, open_side="-x")
    cavity = ((-w / 2, -d / 2 + t, t), (w / 2 - t, d / 2 - t, h - t))
    return FixtureGeometry("microwave", tuple(parts), cavity=cavity)


def table(w: float = 0.26, d: float = 0.26, h: float = 0.025) -> FixtureGeometry:
    """A low wooden table top (a board on short legs, modelled as one slab)."""
    return FixtureGeometry("table", (Part((0, 0, h / 2), (w / 2, d / 2, h / 2), WOOD),))


def roof(geom: FixtureGeometry) -> tuple[Vec3, Vec3] | None:
    """The top face (lo, hi) of the part that covers ``geom``'s cavity from above (the microwave's
    roof: a surface a place can put an object on), or None (no cavity, or an open one: the sink)."""
    if geom.cavity is None:
        return None
    clo, chi = geom.cavity
    eps = 1e-6
    for p in geom.parts:
        lo, hi = np.subtract(p.center, p.half), np.add(p.center, p.half)
        if lo[2] >= chi[2] - eps and all(lo[i] <= clo[i] + eps and hi[i] >= chi[i] - eps for i in (0, 1)):
            return (float(lo[0]), float(lo[1]), float(hi[2])), (float(hi[0]), float(hi[1]), float(hi[2]))
    return None


BUILDERS = {"counter": counter, "sink": sink, "stove": stove, "microwave": microwave, "table": table}


def fixture_geometry(name: str) -> FixtureGeometry:
    """Geometry of a fixture type by name."""
    return BUILDERS[name]()
