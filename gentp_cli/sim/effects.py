"""State effects of the kitchen and the colours that show them.

Food becomes Cooked when it rests on a pan while the pan rests on the stove's burner; a towel
becomes Soaked when it rests in the sink. Both recolour the object (as BEHAVIOR does), so the
camera sees the change.
"""

from __future__ import annotations

import numpy as np
import sapien

from .. import symbols

#: The flag the kitchen's rules (:func:`newly_true`) can turn on for an object of each category.
FLAG_OF_CATEGORY = {"food": "cooked", "towel": "soaked"}
COOKED_RGB = np.array([0.35, 0.20, 0.08])
SOAKED_RGB = np.array([0.10, 0.22, 0.55])
TINT = 0.75


def state_color(base, cooked: bool, soaked: bool) -> list[float]:
    """The rgba an instance of colour ``base`` shows in this state."""
    rgb = np.asarray(base[:3], dtype=float)
    if cooked:
        rgb = (1 - TINT) * rgb + TINT * COOKED_RGB
    if soaked:
        rgb = (1 - TINT) * rgb + TINT * SOAKED_RGB
    return [float(v) for v in rgb] + [float(base[3])]


def set_color(actor, rgba: list[float]) -> None:
    """Recolour every render part of an actor (all sub-scenes)."""
    for ent in actor._objs:
        rb = ent.find_component_by_type(sapien.render.RenderBodyComponent)
        for shape in rb.render_shapes:
            for part in shape.parts:
                part.material.set_base_color(rgba)


def refresh_colors(env) -> None:
    """Make every role object's colour match its flags."""
    for role, actor in env.actors.items():
        f = env.flags[role]
        set_color(actor, state_color(env.assignment[role].color, f["cooked"], f["soaked"]))


def set_flag(env, role: str, flag: str, value: bool) -> None:
    """Set ``cooked`` or ``soaked`` on a role and update its colour."""
    env.flags[role][flag] = bool(value)
    f = env.flags[role]
    set_color(env.actors[role], state_color(env.assignment[role].color, f["cooked"], f["soaked"]))


def newly_true(env, state: symbols.SceneState) -> list[tuple[str, str]]:
    """(role, flag) pairs that the kitchen's rules turn on in ``state``."""
    out = []
    cats = {r: i.category for r, i in env.assignment.items()}
    for role, cat in cats.items():
        flag = FLAG_OF_CATEGORY.get(cat)
        if flag is None or env.flags[role][flag]:
            continue
        if flag == "cooked":
            pans = [p for p, c in cats.items() if c == "pan"]
            if any(symbols.holds(state, "OnTop", (role, p)) and "stove" in state.bodies
                   and symbols.holds(state, "OnTop", (p, "stove")) for p in pans):
                out.append((role, "cooked"))
        elif flag == "soaked" and "sink" in state.bodies:
            if symbols.holds(state, "OnTop", (role, "sink")) or symbols.holds(state, "Inside", (role, "sink")):
                out.append((role, "soaked"))
    return out


def apply_effects(env) -> list[tuple[str, str]]:
    """Apply the state effects to the current scene; returns what changed."""
    changed = newly_true(env, env.symbolic_state())
    for role, flag in changed:
        set_flag(env, role, flag, True)
    return changed
