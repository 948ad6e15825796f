"""Objects present in every set: folded towels and the frying pan."""

from __future__ import annotations

import numpy as np

from .meshes import concatenate, revolve_profile, rounded_box
from .shape import COACD, HULL, Piece, Shape, convex_shape

# Frying-pan dimensions (metres), fixed: the simulator's pan skills rely on them.
PAN_INNER_RADIUS = 0.085      # at the rim: inner diameter 0.17 m
PAN_WALL_HEIGHT = 0.035
PAN_WALL = 0.004
PAN_FLOOR = 0.005
PAN_HANDLE = (0.120, 0.022, 0.018)   # length (X), width (Y), height (Z)
PAN_HANDLE_Z = 0.030          # handle centre height: underside 0.021 m above the pan bottom


def towel(rng: np.random.Generator) -> Shape:
    """A folded towel: a soft-edged slab about 0.14-0.18 x 0.06 x 0.03 m."""
    ext = (rng.uniform(0.140, 0.180), rng.uniform(0.056, 0.062), rng.uniform(0.028, 0.032))
    mesh = rounded_box(ext, rng.uniform(0.008, 0.011))
    mesh.apply_translation((0.0, 0.0, ext[2] / 2.0))
    return convex_shape(mesh)


def pan_profile() -> list[tuple[float, float]]:
    """The closed (r, z) profile of the pan body: floor, flared low wall, rim, inner wall."""
    rim_out = PAN_INNER_RADIUS + PAN_WALL
    base = rim_out - 0.009
    return [(0.0, 0.0), (base - 0.004, 0.0), (base, 0.003), (rim_out, PAN_WALL_HEIGHT),
            (PAN_INNER_RADIUS, PAN_WALL_HEIGHT), (base - PAN_WALL - 0.001, PAN_FLOOR + 0.002),
            (base - PAN_WALL - 0.004, PAN_FLOOR), (0.0, PAN_FLOOR)]


def pan(rng: np.random.Generator) -> Shape:
    """A shallow frying pan centred on the Z axis, with a straight handle pointing along +X.

    The handle starts inside the wall at the rim; its centre is the shape's grasp point.
    """
    del rng  # the pan is fixed
    body = revolve_profile(pan_profile(), 48)
    length, width, height = PAN_HANDLE
    start = PAN_INNER_RADIUS + PAN_WALL / 2.0 - 0.002
    handle = rounded_box(PAN_HANDLE, 0.004)
    centre = np.array([start + length / 2.0, 0.0, PAN_HANDLE_Z])
    handle.apply_translation(centre)
    pieces = (Piece(body, COACD), Piece(handle, HULL))
    return Shape(concatenate([body, handle]), pieces, grasp_point=tuple(float(v) for v in centre))
