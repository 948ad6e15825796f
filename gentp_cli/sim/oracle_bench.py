"""``gentp bench oracle``: run a task's ground-truth plan over seeded episodes."""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING

import click
import numpy as np

from .. import symbols
from ..config import check_held_tilt
from ..errors import UserError
from ..objects.manifest import load_library
from ..paths import runs_dir
from ..provenance import ensure_dir, git_revision, now_iso, write_json
from .instances import choose_instances
from .spec import load_spec

if TYPE_CHECKING:
    from .episode import Episode


def make_env(task: str, objects, layout=None, **kw):
    """The task's registered env (CPU sim, lavapipe rendering, obs rendered on demand)."""
    import gymnasium as gym

    from . import registration
    spec = load_spec(task)
    registration.register_all()
    return gym.make(spec.env_id, objects=objects, layout=layout, **kw).unwrapped


def _describe(ep: Episode) -> str:
    steps = ", ".join(f"{s.result.skill} {s.result.target or '-'}:{'ok' if s.result.success else s.result.reason}"
                      for s in ep.steps)
    return f"seed {ep.seed} [{ep.layout}] {'SUCCESS' if ep.success else 'fail'}: {steps}"


def _record(rec, i: int, ep: Episode, spec) -> None:
    goal_atoms = [lit.key() for lit in symbols.parse_goal(spec.goal, spec.names).literals]
    rec.predicates(i, 0, ep.truth_before)
    for k, s in enumerate(ep.steps):
        rec.frame(i, k, s.frame)
        r = s.result
        rec.skill(i, k, r.skill, r.pixel, r.point, r.success, r.reason)
        rec.predicates(i, k + 1, s.truth_after)
    rec.frame(i, len(ep.steps), ep.final_frame)
    rec.text(i, len(ep.steps), f"goal {spec.goal}: {'reached' if ep.success else 'not reached'} "
             f"({', '.join(a for a in goal_atoms)})")


def run_bench_oracle(task: str, layout: str | None, objects: str, episodes: int, seed: int,
                     record: bool, out: Path | None, held_tilt: float = 0.0) -> dict:
    """Run ``episodes`` oracle episodes; print one line each and ``oracle success: K/N`` last."""
    if episodes < 1:
        raise UserError(f"--episodes must be at least 1 (got {episodes})")
    if seed < 0:
        raise UserError(f"--seed must be a non-negative integer (got {seed})")
    check_held_tilt(held_tilt)
    spec = load_spec(task)
    lay = spec.layout(layout) if layout is not None else (spec.layouts[0] if len(spec.layouts) == 1 else None)
    choose_instances(spec.roles, load_library(), objects, np.random.default_rng(0))   # bad --objects: before the sim
    tag = f"{spec.name}-{lay.name if lay else 'all'}-{objects}"
    out = ensure_dir(out or runs_dir() / "oracle" / tag)
    from .episode import run_oracle_episode                 # torch and ManiSkill: once the input is valid
    env = make_env(task, objects, layout=lay.name if lay else None, held_tilt=held_tilt)
    rec = None
    if record:
        from ..viz.recording import EpisodeRecorder
        rec = EpisodeRecorder(out / "oracle.rrd", application=f"gentp-oracle-{tag}")
    t0, rows, wins = time.time(), [], 0
    try:
        for i in range(episodes):
            ep = run_oracle_episode(env, seed + i)
            wins += ep.success
            click.echo(_describe(ep))
            rows.append({"seed": ep.seed, "layout": ep.layout, "instances": ep.instances, "success": ep.success,
                         "steps": [s.result.to_dict() for s in ep.steps]})
            if rec:
                _record(rec, i, ep, spec)
    finally:
        env.close()
        if rec:
            rec.close()
    result = {"task": spec.name, "layout": lay.name if lay else "all", "objects": objects, "episodes": episodes,
              "seed": seed, "successes": wins, "success_rate": wins / episodes, "wall_s": time.time() - t0,
              "revision": git_revision(), "measured_at": now_iso(), "episodes_detail": rows}
    write_json(out / "results.json", result)
    if rec:
        click.echo(f"recording: {out / 'oracle.rrd'} (open with: rerun {out / 'oracle.rrd'})")
    click.echo(f"oracle success: {wins}/{episodes}")
    return result
