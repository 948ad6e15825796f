"""Closed household-object generators: cans, boxes, bottles, jars (mugs and cups are vessels).

Each fits a top-down Panda grasp: one horizontal side at most 0.065 m, height 0.04 to 0.12 m.
"""

from __future__ import annotations

import numpy as np

from .meshes import revolve_profile, rounded_box
from .shape import Shape, convex_shape


def can(rng: np.random.Generator) -> Shape:
    """A food or drink can: a cylinder with bevelled bottom and top edges."""
    r, h = rng.uniform(0.026, 0.032), rng.uniform(0.070, 0.118)
    b = rng.uniform(0.002, 0.004)
    prof = [(0.0, 0.0), (r - b, 0.0), (r, b), (r, h - b), (r - b, h), (0.0, h)]
    return convex_shape(revolve_profile(prof, 36))


def box(rng: np.random.Generator) -> Shape:
    """A carton or packet: a box with slightly rounded edges."""
    ext = (rng.uniform(0.050, 0.090), rng.uniform(0.035, 0.062), rng.uniform(0.050, 0.110))
    mesh = rounded_box(ext, rng.uniform(0.002, 0.005))
    mesh.apply_translation((0.0, 0.0, ext[2] / 2.0))
    return convex_shape(mesh)


def bottle(rng: np.random.Generator) -> Shape:
    """A bottle: a cylindrical body, a curved shoulder, a neck and a cap."""
    r, h = rng.uniform(0.025, 0.031), rng.uniform(0.100, 0.118)
    neck, cap_h = rng.uniform(0.010, 0.013), rng.uniform(0.010, 0.016)
    neck_top = h - cap_h
    body_h = (neck_top - 0.012) * rng.uniform(0.60, 0.75)
    shoulder = np.linspace(0.0, 1.0, 7)[1:-1]
    sz = body_h + shoulder * (neck_top - 0.012 - body_h)
    sr = neck + (r - neck) * np.cos(shoulder * np.pi / 2.0)
    prof = [(0.0, 0.0), (r - 0.003, 0.0), (r, 0.003), (r, body_h)]
    prof += list(zip(sr.tolist(), sz.tolist()))
    prof += [(neck, neck_top - 0.012), (neck, neck_top), (neck + 0.0015, neck_top),
             (neck + 0.0015, h - 0.001), (neck + 0.0005, h), (0.0, h)]
    return convex_shape(revolve_profile(prof, 36))


def jar(rng: np.random.Generator) -> Shape:
    """A jar: a squat cylinder with a shoulder and a slightly wider screw lid."""
    r, h = rng.uniform(0.027, 0.030), rng.uniform(0.060, 0.090)
    lid_h = rng.uniform(0.010, 0.015)
    body_top = h - lid_h - 0.004
    prof = [(0.0, 0.0), (r - 0.003, 0.0), (r, 0.003), (r, body_top), (r - 0.003, body_top + 0.004),
            (r + 0.0015, body_top + 0.004), (r + 0.0015, h - 0.0015), (r, h), (0.0, h)]
    return convex_shape(revolve_profile(prof, 36))
