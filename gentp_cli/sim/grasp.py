"""A rigid hold after a confirmed grasp: a drive between the TCP and the object with locked
linear limits and a stiff slerp drive (verified in shared/examples/maniskill/t_attach.py)."""

from __future__ import annotations

import sapien


def attach(env, role: str) -> None:
    """Weld the object ``role`` to the TCP at their current relative pose."""
    detach(env)
    link, actor = env.agent.tcp, env.actors[role]
    rel = actor.pose.inv() * link.pose
    drive = env.scene.create_drive(link, sapien.Pose(), actor, rel)
    for c in drive._objs:
        c.set_limit_x(0, 0)
        c.set_limit_y(0, 0)
        c.set_limit_z(0, 0)
        c.set_drive_property_slerp(stiffness=1e5, damping=1e3, force_limit=1e6)
    env.attachment = drive
    env.held = role


def detach(env) -> None:
    """Release whatever is welded to the TCP (no-op when nothing is)."""
    drive = getattr(env, "attachment", None)
    if drive is not None:
        for c in drive._objs:
            c.entity.remove_component(c)
    env.attachment = None
    env.held = None
