"""``gentp sim skill``: run skills at pixels a person chose, and show what happened."""

from __future__ import annotations

from pathlib import Path

import click

from .. import symbols
from ..config import check_held_tilt
from ..errors import UserError
from .camera import check_pixel
from .episode import reset_episode
from .oracle_bench import make_env
from .skills import SKILLS, execute


def parse_pixel(text: str, shape: tuple[int, int]) -> tuple[int, int]:
    """``"ROW,COL"`` -> (row, col), checked against the image ``shape``."""
    parts = str(text).replace(" ", "").split(",")
    if len(parts) != 2 or not all(p.lstrip("-").isdigit() for p in parts):
        raise UserError(f"pixel '{text}' must be ROW,COL with integers, e.g. 64,80")
    pixel = (int(parts[0]), int(parts[1]))
    check_pixel(pixel, shape)
    return pixel


def run_sim_skill(task: str, steps: list[tuple[str, str]], layout, objects, seed: int, save: Path | None,
                  held_tilt: float = 0.0) -> None:
    """Validate every step, then run them in one seeded episode, printing each result."""
    for skill, _ in steps:
        if skill not in SKILLS:
            raise UserError(f"unknown skill '{skill}'; valid: {', '.join(SKILLS)}")
    check_held_tilt(held_tilt)
    env = make_env(task, objects, layout=layout, held_tilt=held_tilt)
    try:
        pixels = [parse_pixel(p, (env.image_size, env.image_size)) for _, p in steps]
        reset_episode(env, seed)
        for i, ((skill, _), pixel) in enumerate(zip(steps, pixels)):
            frame = env.observe()
            _save(save, i, frame)
            r = execute(env, frame, skill, pixel)
            point = "-" if r.point is None else "(" + ", ".join(f"{v:.3f}" for v in r.point) + ")"
            click.echo(f"{skill} at {pixel} on {r.target or 'background'} -> point {point}: "
                       f"{'ok' if r.success else r.reason}" + (f"; effects {list(r.effects)}" if r.effects else ""))
        _save(save, len(steps), env.observe())
        truth = symbols.evaluate(env.symbolic_state(), env.task.names)
        click.echo("true now: " + symbols.format_state(truth))
    finally:
        env.close()


def _save(folder: Path | None, i: int, frame) -> None:
    if folder is None:
        return
    import imageio.v2 as imageio
    folder.mkdir(parents=True, exist_ok=True)
    imageio.imwrite(folder / f"obs_{i:02d}.png", frame.rgb)
