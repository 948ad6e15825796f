"""Which object instances fill a task's roles, and how an instance becomes a SAPIEN actor."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np
import sapien
import trimesh

from ..objects.library import Instance

FRICTION = (1.2, 1.0, 0.0)   # static, dynamic, restitution: grippy, no bounce
ANGULAR_DAMPING = 2.0
LINEAR_DAMPING = 0.3


@lru_cache(maxsize=512)
def _part_mesh(path: Path) -> trimesh.Trimesh:
    return trimesh.load(path, force="mesh", process=False)


def hull_vertices(inst: Instance) -> np.ndarray:
    """(N, 3) vertices of all convex collision parts, in the object frame."""
    return np.concatenate([np.asarray(_part_mesh(p).vertices) for p in inst.collision])


def build_actor(scene, inst: Instance, name: str):
    """A dynamic ManiSkill actor for ``inst`` with its visual mesh, convex parts and mass."""
    b = scene.create_actor_builder()
    b.add_visual_from_file(str(inst.visual), material=sapien.render.RenderMaterial(base_color=list(inst.color)))
    vols = [max(abs(_part_mesh(p).volume), 1e-7) for p in inst.collision]
    density = inst.mass / sum(vols)
    mat = sapien.pysapien.physx.PhysxMaterial(*FRICTION)
    for p in inst.collision:
        b.add_convex_collision_from_file(str(p), material=mat, density=density)
    b.initial_pose = sapien.Pose(p=[0, 0, 1.0 + 0.3 * len(name)])
    actor = b.build(name=name)
    for ent in actor._objs:     # rolling and sliding die out as on a real, slightly rough surface
        body = ent.find_component_by_type(sapien.physx.PhysxRigidDynamicComponent)
        body.set_angular_damping(ANGULAR_DAMPING)
        body.set_linear_damping(LINEAR_DAMPING)
    return actor


@lru_cache(maxsize=512)
def _surface_points(visual: Path) -> np.ndarray:
    mesh = trimesh.load(visual, force="mesh")
    pts, _ = trimesh.sample.sample_surface(mesh, 800, seed=0)
    return np.asarray(pts, dtype=float)


def surface_points(inst: Instance) -> np.ndarray:
    """(N, 3) evenly spread surface samples of the instance, object frame (cached)."""
    return _surface_points(inst.visual)
