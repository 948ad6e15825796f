"""Open vessels: bowls, mugs (with a handle) and cups, as closed revolved solids.

Each vessel is one watertight solid of revolution (outer wall, rim, inner wall, floor); the
mug handle is a separate closed tube whose ends sit inside the wall. Vessel bodies are
decomposed with CoACD so the cavity stays open; handles become a few convex hull segments.
"""

from __future__ import annotations

import numpy as np

from .meshes import concatenate, hull, revolve_profile, tube
from .shape import COACD, HULL, Piece, Shape, concave_shape

Profile = list[tuple[float, float]]


def _inner_wall(r_out: np.ndarray, z_out: np.ndarray, wall: float, z_query: np.ndarray) -> np.ndarray:
    """Radii of the inner wall: the outer (r, z) curve offset inward by ``wall`` along its normals."""
    dr, dz = np.gradient(r_out), np.gradient(z_out)
    norm = np.hypot(dr, dz)
    r_in, z_in = r_out - wall * dz / norm, z_out + wall * dr / norm
    order = np.argsort(z_in)
    return np.interp(z_query, z_in[order], r_in[order])


def bowl_profile(rim_r: float, depth: float, wall: float, floor: float, base_frac: float,
                 power: float, foot_h: float = 0.0, foot_frac: float = 0.85, n: int = 16) -> Profile:
    """The closed (r, z) profile of a bowl: foot, outer wall, flat rim, inner wall, floor.

    ``power`` < 1 gives a rounded bowl, 1 a conical one; ``base_frac`` is the base radius as a
    fraction of the rim radius (the flare); ``depth`` is measured from the inner floor to the rim.
    """
    base_r, z0 = rim_r * base_frac, foot_h
    top, floor_top = foot_h + floor + depth, foot_h + floor
    u = np.linspace(0.0, 1.0, 60) ** 1.5
    z_fine = z0 + u * (top - z0)
    r_fine = base_r + (rim_r - base_r) * u ** power
    z_out = z0 + (np.linspace(0.0, 1.0, n) ** 1.5) * (top - z0)
    r_out = np.interp(z_out, z_fine, r_fine)
    z_in = np.linspace(top, floor_top, n)
    r_in = _inner_wall(r_fine, z_fine, wall, z_in)
    prof: Profile = [(0.0, 0.0)]
    if foot_h > 0:
        prof += [(base_r * foot_frac, 0.0), (base_r * foot_frac, foot_h)]
    prof += list(zip(r_out.tolist(), z_out.tolist()))
    prof += list(zip(r_in.tolist(), z_in.tolist())) + [(0.0, floor_top)]
    return prof


def bowl(rng: np.random.Generator) -> Shape:
    """A bowl: rim diameter 0.12-0.17 m, inner depth 0.035-0.06 m, wall 4-8 mm, varied flare and foot."""
    wall = rng.uniform(0.004, 0.008)
    foot = rng.uniform(0.004, 0.008) if rng.uniform() < 0.5 else 0.0
    prof = bowl_profile(rim_r=rng.uniform(0.060, 0.085), depth=rng.uniform(0.035, 0.060), wall=wall,
                        floor=rng.uniform(max(wall, 0.005), 0.009), base_frac=rng.uniform(0.45, 0.72),
                        power=rng.uniform(0.55, 1.3), foot_h=foot, foot_frac=rng.uniform(0.75, 0.9))
    return concave_shape(revolve_profile(prof, 40))


def cup(rng: np.random.Generator) -> Shape:
    """A drinking cup: an open, slightly tapered cylinder (rim diameter at most 0.065 m)."""
    top_r, h = rng.uniform(0.029, 0.0322), rng.uniform(0.075, 0.095)
    base_r, wall, floor = top_r * rng.uniform(0.72, 0.85), rng.uniform(0.0028, 0.0035), 0.005
    slope = (top_r - base_r) / h
    prof = [(0.0, 0.0), (base_r, 0.0), (top_r, h), (top_r - wall, h),
            (base_r + slope * floor - wall, floor), (0.0, floor)]
    return concave_shape(revolve_profile(prof, 32))


def _mug_handle(body_r: float, wall: float, height: float, rng: np.random.Generator
                ) -> tuple[np.ndarray, float]:
    """The centreline (in the XZ plane, at +X) and tube radius of a C-shaped mug handle."""
    reach, half_h = rng.uniform(0.018, 0.024), min(rng.uniform(0.022, 0.030), 0.38 * height)
    radius, zc = rng.uniform(0.004, 0.0055), height * rng.uniform(0.50, 0.54)
    phi = np.linspace(0.0, np.pi, 17)
    pts = np.stack([body_r - wall / 2.0 + reach * np.sin(phi), np.zeros_like(phi),
                    zc + half_h * np.cos(phi)], axis=1)
    return pts, radius


def mug(rng: np.random.Generator) -> Shape:
    """A mug: an open cylinder (diameter at most 0.064 m) with a C-shaped handle at +X."""
    r, h = rng.uniform(0.028, 0.032), rng.uniform(0.080, 0.100)
    wall, floor = rng.uniform(0.0035, 0.0045), 0.006
    prof = [(0.0, 0.0), (r - 0.003, 0.0), (r, 0.003), (r, h), (r - wall, h), (r - wall, floor), (0.0, floor)]
    body = revolve_profile(prof, 32)
    centre, radius = _mug_handle(r, wall, h, rng)
    up = (0.0, 1.0, 0.0)
    handle = tube(centre, np.full(len(centre), radius), sections=12, up=up)
    segments = [hull(tube(centre[i:i + 5], np.full(5, radius), sections=12, up=up).vertices)
                for i in range(0, len(centre) - 1, 4)]
    pieces = (Piece(body, COACD),) + tuple(Piece(s, HULL) for s in segments)
    return Shape(concatenate([body, handle]), pieces)
