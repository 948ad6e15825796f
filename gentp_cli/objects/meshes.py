"""Mesh primitives for the procedural library: revolves, swept tubes, hulls, OBJ text.

Every function here is deterministic (no random state); generators pass their own
``numpy.random.Generator`` values in as plain numbers. Meshes are in metres, Z up.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import trimesh

# A point is "inside" a convex part when it is this far (metres) or more behind every face.
HULL_TOLERANCE = 1e-9


def oriented(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """Flip the winding when a closed mesh has negative signed volume (normals inward)."""
    if mesh.is_watertight and mesh.volume < 0:
        mesh.invert()
    return mesh


def revolve_profile(profile: Sequence[Sequence[float]], sections: int = 40) -> trimesh.Trimesh:
    """A closed solid of revolution about Z from an (r, z) profile that starts and ends on the axis."""
    prof = np.asarray(profile, dtype=np.float64)
    if abs(prof[0, 0]) > 1e-12 or abs(prof[-1, 0]) > 1e-12:
        raise ValueError("profile must start and end on the axis (r == 0)")
    mesh = trimesh.creation.revolve(prof, sections=sections)
    mesh.merge_vertices()
    return oriented(mesh)


def _frames(points: np.ndarray, up: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-point normal and binormal of a centreline, with ``up`` as the binormal reference."""
    tangents = np.gradient(points, axis=0)
    tangents /= np.linalg.norm(tangents, axis=1, keepdims=True)
    normals = np.cross(up[None, :], tangents)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    binormals = np.cross(tangents, normals)
    return normals, binormals


def tube(points: np.ndarray, radii: np.ndarray, sections: int = 24,
         up: Sequence[float] = (0.0, 0.0, 1.0), squash: float = 1.0) -> trimesh.Trimesh:
    """A closed tube swept along ``points`` with per-point ``radii``.

    An end with radius 0 becomes a pole (a pointed or rounded tip, depending on the radii next
    to it); an end with a positive radius gets a flat cap. ``squash`` scales the cross-section
    along the binormal (the ``up`` side), for flattened shapes such as a baguette.
    """
    points = np.asarray(points, dtype=np.float64)
    radii = np.where(np.asarray(radii, dtype=np.float64) < 1e-7, 0.0, np.asarray(radii, dtype=np.float64))
    normals, binormals = _frames(points, np.asarray(up, dtype=np.float64))
    theta = np.linspace(0.0, 2.0 * np.pi, sections, endpoint=False)
    ring_idx = [i for i in range(len(points)) if radii[i] > 0]
    verts = [points[i][None, :] + radii[i] * (np.cos(theta)[:, None] * normals[i]
                                              + squash * np.sin(theta)[:, None] * binormals[i])
             for i in ring_idx]
    vertices = np.concatenate(verts + [points[0][None, :], points[-1][None, :]])
    n_rings, start_pole, end_pole = len(ring_idx), len(ring_idx) * sections, len(ring_idx) * sections + 1
    faces = []
    j = np.arange(sections)
    k = (j + 1) % sections
    for r in range(n_rings - 1):
        a, b = r * sections, (r + 1) * sections
        faces.append(np.stack([a + j, b + j, b + k], axis=1))
        faces.append(np.stack([a + j, b + k, a + k], axis=1))
    faces.append(np.stack([np.full(sections, start_pole), j, k], axis=1))
    last = (n_rings - 1) * sections
    faces.append(np.stack([np.full(sections, end_pole), last + k, last + j], axis=1))
    mesh = trimesh.Trimesh(vertices, np.concatenate(faces), process=True)
    return oriented(mesh)


def hull(points: np.ndarray) -> trimesh.Trimesh:
    """The convex hull of a point cloud, as a closed outward-facing mesh."""
    return oriented(trimesh.convex.convex_hull(np.asarray(points, dtype=np.float64)))


def farthest_points(points: np.ndarray, count: int) -> np.ndarray:
    """A deterministic, evenly spread subset of ``count`` points (greedy farthest-point sampling)."""
    pts = np.asarray(points, dtype=np.float64)
    if len(pts) <= count:
        return pts
    order = np.lexsort((pts[:, 2], pts[:, 1], pts[:, 0]))
    chosen = [int(order[-1])]
    dist = np.linalg.norm(pts - pts[chosen[0]], axis=1)
    for _ in range(count - 1):
        nxt = int(np.argmax(dist))
        chosen.append(nxt)
        dist = np.minimum(dist, np.linalg.norm(pts - pts[nxt], axis=1))
    return pts[np.sort(chosen)]


def reduced_hull(points: np.ndarray, max_vertices: int) -> trimesh.Trimesh:
    """The convex hull of ``points`` with at most ``max_vertices`` vertices (PhysX allows 255)."""
    part = hull(points)
    for target in (max_vertices, max_vertices * 3 // 4, max_vertices // 2):
        if len(part.vertices) <= max_vertices:
            break
        part = hull(farthest_points(part.vertices, target))
    return part


def unit_sphere_points(subdivisions: int = 2) -> np.ndarray:
    """Vertices of an icosphere of radius 1 (deterministic)."""
    return np.asarray(trimesh.creation.icosphere(subdivisions=subdivisions).vertices, dtype=np.float64)


def rounded_box(extents: Sequence[float], radius: float) -> trimesh.Trimesh:
    """A box with rounded edges and corners, exactly ``extents`` in size, centred at the origin."""
    ext = np.asarray(extents, dtype=np.float64)
    radius = float(min(radius, 0.49 * ext.min()))
    half = ext / 2.0 - radius
    sphere = unit_sphere_points(2) * radius
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    mesh = hull((corners[:, None, :] + sphere[None, :, :]).reshape(-1, 3))
    return scale_to_extents(mesh, ext)


def scale_to_extents(mesh: trimesh.Trimesh, extents: Sequence[float]) -> trimesh.Trimesh:
    """Scale per axis so the bounding box is exactly ``extents``, keeping its centre."""
    ext = np.asarray(extents, dtype=np.float64)
    centre = mesh.bounds.mean(axis=0)
    mesh = mesh.copy()
    mesh.vertices = (mesh.vertices - centre) * (ext / mesh.extents) + centre
    return mesh


def bottom_centre_offset(bounds: np.ndarray) -> np.ndarray:
    """The translation that puts the centre of a bounding box's bottom face at the origin."""
    lo, hi = np.asarray(bounds, dtype=np.float64)
    return -np.array([(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, lo[2]])


def concatenate(meshes: Sequence[trimesh.Trimesh]) -> trimesh.Trimesh:
    """One mesh holding every input mesh as a separate closed component."""
    if len(meshes) == 1:
        return meshes[0].copy()
    return trimesh.util.concatenate(list(meshes))


def quantize(mesh: trimesh.Trimesh, decimals: int = 6) -> trimesh.Trimesh:
    """Round vertices to ``decimals`` (micrometres), so the written OBJ is exactly the mesh used."""
    return trimesh.Trimesh(np.round(np.asarray(mesh.vertices, dtype=np.float64), decimals) + 0.0,
                           np.asarray(mesh.faces, dtype=np.int64), process=False)


def obj_text(mesh: trimesh.Trimesh, normals: bool = True, header: str = "gentp mesh") -> str:
    """A minimal, byte-stable Wavefront OBJ (vertices, optional vertex normals, triangles)."""
    verts = np.round(np.asarray(mesh.vertices, dtype=np.float64), 6) + 0.0
    lines = [f"# {header}", f"# vertices {len(verts)} faces {len(mesh.faces)}"]
    lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in verts]
    faces = np.asarray(mesh.faces, dtype=np.int64) + 1
    if normals:
        vn = np.round(np.asarray(mesh.vertex_normals, dtype=np.float64), 5) + 0.0
        lines += [f"vn {x:.5f} {y:.5f} {z:.5f}" for x, y, z in vn]
        lines += [f"f {a}//{a} {b}//{b} {c}//{c}" for a, b, c in faces]
    else:
        lines += [f"f {a} {b} {c}" for a, b, c in faces]
    return "\n".join(lines) + "\n"


def read_obj(text: str) -> trimesh.Trimesh:
    """Parse the vertices and triangles of an OBJ written by :func:`obj_text` (no processing)."""
    verts, faces = [], []
    for line in text.splitlines():
        if line.startswith("v "):
            verts.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("f "):
            faces.append([int(tok.split("/")[0]) - 1 for tok in line.split()[1:4]])
    return trimesh.Trimesh(np.array(verts, dtype=np.float64).reshape(-1, 3),
                           np.array(faces, dtype=np.int64).reshape(-1, 3), process=False)


def points_in_convex(points: np.ndarray, convex: trimesh.Trimesh,
                     tolerance: float = HULL_TOLERANCE) -> np.ndarray:
    """Which ``points`` lie inside the convex mesh ``convex`` (half-space test, no ray casting)."""
    pts = np.atleast_2d(np.asarray(points, dtype=np.float64))
    tri0 = np.asarray(convex.triangles[:, 0, :])
    normals = np.asarray(convex.face_normals)
    signed = np.einsum("pfk,fk->pf", pts[:, None, :] - tri0[None, :, :], normals)
    return np.all(signed <= tolerance, axis=1)
