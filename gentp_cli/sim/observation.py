"""Render the fixed camera into a :class:`~gentp_cli.sim.camera.Frame`."""

from __future__ import annotations

import numpy as np

from .camera import Frame


def render_frame(env) -> Frame:
    """RGB, depth (m), segmentation and per-name masks of the env's current state."""
    env.scene.update_render(update_sensors=True, update_human_render_cameras=False)
    cam = env.scene.sensors["base_camera"]
    cam.capture()
    data = cam.get_obs(rgb=True, depth=True, position=False, segmentation=True)
    params = cam.get_params()
    rgb = data["rgb"][0].cpu().numpy().astype(np.uint8)
    depth = data["depth"][0, ..., 0].cpu().numpy().astype(np.float32) / 1000.0
    seg = data["segmentation"][0, ..., 0].cpu().numpy().astype(np.int32)
    masks = {name: seg == int(actor.per_scene_id[0]) for name, actor in named_actors(env).items()}
    return Frame(rgb=rgb, depth=depth, seg=seg, K=params["intrinsic_cv"][0].cpu().numpy().astype(np.float64),
                 extrinsic=params["extrinsic_cv"][0].cpu().numpy().astype(np.float64), masks=masks)


def named_actors(env) -> dict:
    """Every role object and fixture actor by name (roles first)."""
    return {**env.actors, **env.fixtures}
