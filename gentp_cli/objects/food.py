"""Food generators: fruit, vegetables, bread, meat, eggs, cheese.

Every food fits a top-down Panda grasp: one horizontal side at most 0.065 m, height 0.025 to
0.07 m, the longest horizontal side at most 0.10 m. Elongated foods lie along X.
Each function takes a seeded ``numpy.random.Generator`` and returns a :class:`Shape`.
"""

from __future__ import annotations

import numpy as np
import trimesh

from .meshes import hull, revolve_profile, scale_to_extents, tube, unit_sphere_points
from .shape import Shape, convex_shape


def _arc(length: float, sagitta: float, n: int) -> np.ndarray:
    """``n`` points of a circular arc in the XY plane: chord ``length`` along X, bulging to +Y."""
    t = np.linspace(0.0, 1.0, n)
    if sagitta < 1e-6:
        return np.stack([(t - 0.5) * length, np.zeros(n), np.zeros(n)], axis=1)
    rc = (length ** 2 / 4.0 + sagitta ** 2) / (2.0 * sagitta)
    half = np.arcsin(length / (2.0 * rc))
    ang = (t * 2.0 - 1.0) * half
    return np.stack([rc * np.sin(ang), rc * np.cos(ang) - rc * np.cos(half), np.zeros(n)], axis=1)


def _capsule_radii(s: np.ndarray, length: float, radius: float) -> np.ndarray:
    """Radii of a capsule of ``length`` along arc length ``s``: hemispherical ends, 0 at the tips."""
    from_end = np.minimum(s, length - s)
    inner = np.clip(1.0 - ((radius - from_end) / radius) ** 2, 0.0, 1.0)
    return np.where(from_end < radius, radius * np.sqrt(inner), radius)


def _fruit_profile(width: float, height: float, dimple_bottom: float, dimple_top: float,
                   top_bulge: float, n: int = 22) -> list[tuple[float, float]]:
    """An (r, z) profile of a round fruit with dimples on the axis and a wider top."""
    phi = np.linspace(0.0, np.pi, n)[1:-1]
    r = width / 2.0 * np.sin(phi) * (1.0 - top_bulge * np.cos(phi))
    z = height / 2.0 * (1.0 - np.cos(phi))
    return [(0.0, dimple_bottom)] + list(zip(r.tolist(), z.tolist())) + [(0.0, height - dimple_top)]


def apple(rng: np.random.Generator) -> Shape:
    """An apple: a revolved, slightly top-heavy sphere with dimples at stem and base."""
    w, h = rng.uniform(0.055, 0.064), rng.uniform(0.050, 0.060)
    prof = _fruit_profile(w, h, rng.uniform(0.002, 0.004), rng.uniform(0.005, 0.009), rng.uniform(0.04, 0.10))
    return convex_shape(scale_to_extents(revolve_profile(prof, 32), (w, w, h)))


def orange(rng: np.random.Generator) -> Shape:
    """An orange: a nearly round, slightly flattened revolved sphere."""
    w = rng.uniform(0.056, 0.064)
    h = w * rng.uniform(0.90, 0.97)
    prof = _fruit_profile(w, h, 0.0015, 0.0025, rng.uniform(0.0, 0.03))
    return convex_shape(scale_to_extents(revolve_profile(prof, 32), (w, w, h)))


def tomato(rng: np.random.Generator) -> Shape:
    """A tomato: a flattened sphere with 4-6 shallow lobes and a dimpled top."""
    w = rng.uniform(0.050, 0.064)
    h = w * rng.uniform(0.68, 0.80)
    v = unit_sphere_points(3)
    theta = np.arctan2(v[:, 1], v[:, 0])
    lobes = 1.0 + rng.uniform(0.03, 0.06) * np.cos(int(rng.integers(4, 7)) * theta) * (1.0 - np.abs(v[:, 2]))
    v = v * np.stack([lobes, lobes, np.ones(len(v))], axis=1)
    rxy = np.linalg.norm(v[:, :2], axis=1)
    v[:, 2] -= np.where(v[:, 2] > 0, rng.uniform(0.08, 0.14) * np.exp(-(rxy / 0.35) ** 2), 0.0)
    mesh = trimesh.Trimesh(v, trimesh.creation.icosphere(subdivisions=3).faces, process=False)
    return convex_shape(scale_to_extents(mesh, (w, w, h)))


def potato(rng: np.random.Generator) -> Shape:
    """A potato: an ellipsoid with smooth random bumps."""
    ext = (rng.uniform(0.070, 0.090), rng.uniform(0.045, 0.060), rng.uniform(0.035, 0.048))
    v = unit_sphere_points(3)
    bump = np.zeros(len(v))
    for _ in range(5):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        bump += rng.uniform(0.03, 0.07) * np.cos(rng.uniform(1.5, 3.0) * (v @ axis) + rng.uniform(0, 2 * np.pi))
    mesh = trimesh.Trimesh(v * (1.0 + bump)[:, None], trimesh.creation.icosphere(subdivisions=3).faces,
                           process=False)
    return convex_shape(scale_to_extents(mesh, ext))


def banana(rng: np.random.Generator) -> Shape:
    """A banana: a curved tube lying flat, tapering to both tips."""
    length, sag, radius = rng.uniform(0.080, 0.088), rng.uniform(0.014, 0.022), rng.uniform(0.0150, 0.0175)
    n = 30
    u = np.linspace(0.0, 1.0, n)
    radii = radius * np.sin(np.pi * u) ** rng.uniform(0.45, 0.65)
    return convex_shape(tube(_arc(length, sag, n), radii, sections=18, squash=0.92))


def carrot(rng: np.random.Generator) -> Shape:
    """A carrot: a cone lying along X, rounded at the thick end, tapering to a thin tip."""
    length, radius = rng.uniform(0.085, 0.098), rng.uniform(0.014, 0.017)
    s = np.linspace(0.0, length, 28)
    head = radius * np.sqrt(np.clip(1.0 - ((radius - s) / radius) ** 2, 0.0, 1.0))
    taper = radius * (1.0 - rng.uniform(0.85, 0.92) * np.clip((s - radius) / (length - radius), 0.0, 1.0))
    radii = np.where(s < radius, head, taper)
    radii[-1] = 0.0
    return convex_shape(tube(_arc(length, rng.uniform(0.0, 0.006), len(s)), radii, sections=18))


def sausage(rng: np.random.Generator) -> Shape:
    """A sausage: a slightly bent capsule."""
    length, radius = rng.uniform(0.075, 0.095), rng.uniform(0.013, 0.016)
    s = np.linspace(0.0, length, 30)
    radii = _capsule_radii(s, length, radius)
    return convex_shape(tube(_arc(length, rng.uniform(0.004, 0.012), len(s)), radii, sections=18))


def baguette(rng: np.random.Generator) -> Shape:
    """A baguette: a long, flattened loaf with rounded ends, at most 0.10 m long."""
    length, radius = rng.uniform(0.092, 0.099), rng.uniform(0.019, 0.024)
    u = np.linspace(0.0, 1.0, 30)
    p = rng.uniform(3.0, 5.0)
    radii = radius * np.clip(1.0 - np.abs(2.0 * u - 1.0) ** p, 0.0, 1.0) ** (1.0 / p)
    return convex_shape(tube(_arc(length, rng.uniform(0.0, 0.004), len(u)), radii, sections=20,
                             squash=rng.uniform(0.75, 0.85)))


def drumstick(rng: np.random.Generator) -> Shape:
    """A chicken drumstick lying on its side: bone knob, thin bone, and a fat meaty end."""
    length, radius = rng.uniform(0.090, 0.099), rng.uniform(0.019, 0.023)
    knob, bone, meat = rng.uniform(0.006, 0.008), rng.uniform(0.0045, 0.0055), rng.uniform(0.032, 0.040)
    s = np.linspace(0.0, length, 40)
    r_knob = np.sqrt(np.clip(knob ** 2 - (s - knob) ** 2, 0.0, None))
    r_bone = np.where((s > knob) & (s < length - meat), bone, 0.0)
    r_meat = radius * np.sqrt(np.clip(1.0 - ((s - (length - meat)) / meat) ** 2, 0.0, 1.0))
    radii = np.maximum.reduce([r_knob, r_bone, r_meat])
    radii[0] = radii[-1] = 0.0
    centre = _arc(length, 0.0, len(s))
    centre[:, 2] = np.interp(s, [0.0, knob, length - meat, length], [knob, knob, radius, radius])
    return convex_shape(tube(centre, radii, sections=20))


def egg(rng: np.random.Generator) -> Shape:
    """An egg lying on its side: a revolved, asymmetric oval along X."""
    length = rng.uniform(0.054, 0.062)
    diameter = length * rng.uniform(0.74, 0.80)
    x = np.linspace(-1.0, 1.0, 26)
    radii = np.sqrt(np.clip(1.0 - x ** 2, 0.0, 1.0)) * (1.0 + rng.uniform(0.10, 0.16) * x)
    mesh = tube(_arc(length, 0.0, len(x)), radii * diameter / 2.0, sections=22)
    return convex_shape(scale_to_extents(mesh, (length, diameter, diameter)))


def cheese(rng: np.random.Generator) -> Shape:
    """A cheese wedge: a sector of a wheel, pointing along -X."""
    radius, height = rng.uniform(0.075, 0.095), rng.uniform(0.030, 0.045)
    angle = min(np.radians(rng.uniform(35.0, 50.0)), 2.0 * np.arcsin(0.062 / (2.0 * radius)))
    a = np.linspace(-angle / 2.0, angle / 2.0, 9)
    arc = np.stack([radius * np.cos(a), radius * np.sin(a)], axis=1)
    outline = np.concatenate([[[0.0, 0.0]], arc])
    pts = np.concatenate([np.column_stack([outline, np.full(len(outline), z)]) for z in (0.0, height)])
    return convex_shape(hull(pts))


def steak(rng: np.random.Generator) -> Shape:
    """A raw steak: a thick slab with an irregular rounded outline and chamfered edges."""
    ext = (rng.uniform(0.080, 0.098), rng.uniform(0.052, 0.062), rng.uniform(0.026, 0.032))
    theta = np.linspace(0.0, 2.0 * np.pi, 48, endpoint=False)
    rad = 1.0 + sum(rng.uniform(0.02, 0.07) * np.cos(k * theta + rng.uniform(0, 2 * np.pi)) for k in (2, 3))
    outline = np.stack([rad * np.cos(theta), rad * np.sin(theta)], axis=1)
    layers = [(0.0, 0.85), (0.25, 1.0), (0.75, 1.0), (1.0, 0.88)]
    pts = np.concatenate([np.column_stack([outline * k, np.full(len(outline), z)]) for z, k in layers])
    return convex_shape(scale_to_extents(hull(pts), ext))


def bread(rng: np.random.Generator) -> Shape:
    """A bread loaf: a rounded box with a domed top."""
    ext = (rng.uniform(0.080, 0.096), rng.uniform(0.055, 0.063), rng.uniform(0.045, 0.060))
    corner, shoulder = rng.uniform(0.008, 0.014), rng.uniform(0.45, 0.65)
    t = np.linspace(0.0, 2.0 * np.pi, 40, endpoint=False)
    half = np.array([ext[0] / 2 - corner, ext[1] / 2 - corner])
    quad = np.sign(np.stack([np.cos(t), np.sin(t)], axis=1))
    rect = quad * half + corner * np.stack([np.cos(t), np.sin(t)], axis=1)
    body = np.concatenate([np.column_stack([rect, np.full(len(rect), z)]) for z in (0.0, shoulder)])
    dome = unit_sphere_points(2)
    dome = dome[dome[:, 2] >= 0] * np.array([ext[0] / 2 - 0.002, ext[1] / 2 - 0.002, 1.0 - shoulder])
    dome[:, 2] += shoulder
    return convex_shape(scale_to_extents(hull(np.concatenate([body, dome])), ext))
