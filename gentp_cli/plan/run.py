"""``gentp plan``: search a plan for a goal with a learned model, print it, write it, execute it."""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from ..errors import UserError
from ..provenance import git_revision, now_iso, write_json
from ..sim.spec import check_goal
from .closed_loop import execute_or_replan, rows_to_execute
from .object_sets import check_object_set, episode_objects
from .hand import grasp_state
from .planner import SearchConfig, load_planner_model, plan_from_frame, step_rows
from .sampler import SamplerConfig

if TYPE_CHECKING:
    from ..sim.spec import TaskSpec


@dataclass(frozen=True)
class PlanConfig:
    """`gentp plan`: one goal, one observation, one model."""

    task: str
    """Task spec (rearrangement, cleaning, cooking)."""
    goal: str
    """Conjunction of (optionally negated) predicates over the task's names, e.g. 'Cooked(food) & OnTop(food, bowl)'."""
    model: Path
    """Transition checkpoint folder (gentp train transition), any of the five methods."""
    objects: str = "seen"
    """Object set (seen, unseen1, unseen2, unseen3) or explored (the instances of the model's exploration data)."""
    layout: str | None = None
    """Layout name or 1-based number (default: drawn by the episode)."""
    seed: int = 0
    """Episode seed (and the DAF sampler's)."""
    max_depth: int | None = None
    """Most skills in the plan (default: the task's max_plan_depth)."""
    execute: bool = False
    """Run the plan in the simulator and report success from the ground-truth predicates."""
    replan: bool = False
    """Closed loop: after each executed skill re-encode the real observation and search again."""
    record: bool = False
    """Write plan.rrd: search tree, skill-effect and confidence maps, executed episode."""
    out: Path | None = None
    """Output folder (default: runs/plan/<task>-<time>)."""
    sampler: SamplerConfig = field(default_factory=SamplerConfig)
    merge: bool = True
    time_limit: float = 1000.0
    beam: int = 0
    partial: bool = False
    """With ``execute``: when no plan reaches the goal, execute the best partial plan and search again."""
    narrow: bool = True
    """Skip the (skill, target) pairs that cannot reach the goal in the steps left (SearchConfig.narrow, .lookahead)."""
    reground: bool = False
    """With ``execute``: a later step whose pixel misses its target gets one chosen on the real observation (plan/reground.py)."""
    retries: int = 0
    """With ``execute``: after a failed skill search again at once, avoiding its pixel, this many times at most (closed_loop.py)."""


def warn_coverage(spec: TaskSpec) -> None:
    """Say (stderr) of each object the spec starts where no pretraining scene put one (data/coverage.py)."""
    from ..data.coverage import coverage_warnings
    for line in coverage_warnings(spec):
        click.echo(f"warning: {line}", err=True)


def run_plan(cfg: PlanConfig) -> dict[str, Any]:
    """Validate, load, observe, search, print and write (and optionally execute) one plan."""
    spec, goal = check_goal(cfg.task, cfg.goal)
    check_object_set(cfg.objects)
    warn_coverage(spec)
    depth = spec.max_plan_depth if cfg.max_depth is None else cfg.max_depth
    if depth < 1:
        raise UserError(f"--max-depth must be at least 1 (got {depth})")
    names = list(spec.names)
    lm = load_planner_model(cfg.model, cfg.task, len(names))
    from ..sim.episode import reset_episode
    from ..sim.oracle_bench import make_env
    env = make_env(cfg.task, episode_objects(cfg.objects, lm), cfg.layout, held_tilt=lm.held_tilt)
    reset_episode(env, cfg.seed)
    out = cfg.out or Path("runs") / "plan" / f"{cfg.task}-{time.strftime('%Y%m%d-%H%M%S')}"
    search = SearchConfig(depth, cfg.merge, cfg.time_limit, cfg.beam, narrow=cfg.narrow, lookahead=cfg.narrow)
    frame = env.observe()
    res, info = plan_from_frame(lm, frame, names, goal, cfg.sampler, search, cfg.seed, keep_tree=cfg.record,
                                n_roles=len(spec.roles), holding=grasp_state(env))
    rows = step_rows(res, names, frame, lm.model.param_kind)
    todo = rows_to_execute(res, names, frame, lm.model.param_kind, cfg.partial)
    report = {"task": cfg.task, "goal": str(goal), "method": lm.method, "model": str(cfg.model), "seed": cfg.seed,
              "objects": cfg.objects, "held_tilt": lm.held_tilt, "found": res.found, "confidence": res.confidence,
              "plan": rows,
              "planning_s": res.seconds, "nodes_expanded": res.nodes_expanded, "nodes_bounded": res.bounded,
              "model_evaluations": res.evaluations,
              "timed_out": res.timed_out, "depth_reached": res.depth_reached, "max_depth": depth,
              "initial_predicted": info["root_atoms"], "revision": git_revision(), "written_at": now_iso(),
              **_provenance(cfg),
              "config": {k: (str(v) if isinstance(v, Path) else v) for k, v in asdict(cfg).items()}}
    click.echo(format_plan(report))
    episode = []
    if cfg.execute and not res.found and cfg.partial:
        report["partial_plan"] = todo
        click.echo("partial plan: " + (", ".join(f"{r['skill']} {r['target']}" for r in todo) or
                                       "none (no predicted state satisfies more of the goal than the start)"))
    if cfg.execute and (res.found or cfg.replan or cfg.partial):
        report["execution"] = execute_or_replan(env, lm, names, goal, todo, cfg, search, episode, len(spec.roles))
        ex = report["execution"]
        click.echo(f"executed {len(ex['steps'])} step(s): " + ", ".join(
            f"{s['skill']} {s['hit'] or '-'}:{'ok' if s['success'] else s['reason']}" for s in ex["steps"])
            + (f" ({ex['retried']} retried)" if ex.get("retried") else ""))
        click.echo(f"goal {'reached' if ex['success'] else 'NOT reached'} (ground-truth predicates)")
    write_json(Path(out) / "plan.json", report)
    if cfg.record:
        from ..viz.plan_log import log_plan
        log_plan(Path(out) / "plan.rrd", frame, names, res, info["sampler"], rows, episode)
    click.echo(f"wrote {Path(out) / 'plan.json'}")
    env.close()
    return report


def _provenance(cfg) -> dict[str, str | None]:
    """Checksums of what a plan ran on: the model's weights, the task spec, the simulator's code."""
    from ..sim.code_digest import sim_digest
    from ..sim.spec import spec_digest
    from ..train.checkpoint import model_digest
    return {"model_sha256": model_digest(Path(cfg.model)), "spec_sha256": spec_digest(cfg.task),
            "sim_sha256": sim_digest()}


def format_plan(r: dict[str, Any]) -> str:
    """The plan as a text table (or the reason there is none)."""
    head = (f"{r['method']} on {r['task']}: goal {r['goal']} | {r['planning_s']:.2f} s, "
            f"{r['nodes_expanded']} nodes ({r.get('nodes_bounded', 0)} skipped by the bound), "
            f"{r['model_evaluations']} model evaluations")
    if r["timed_out"] and not r["found"]:
        return head + f"\nno plan found: time limit hit at depth {r['depth_reached']}"
    if not r["found"]:
        return head + f"\nno plan found within {r['max_depth']} steps (predicted goal never reached)"
    if not r["plan"]:
        return head + "\nthe goal already holds in the predicted initial state: empty plan"
    lines = [head, f"{'step':>4}  {'skill':<5}  {'target':<10}  {'pixel':<9}  {'3D point (m)':<22}  "
                   f"{'conf':>5}  predicted state"]
    for s in r["plan"]:
        pt = "-" if s["point"] is None else "(" + ", ".join(f"{v:.3f}" for v in s["point"]) + ")"
        lines.append(f"{s['step']:>4}  {s['skill']:<5}  {s['target']:<10}  {str(tuple(s['pixel'])):<9}  {pt:<22}  "
                     f"{s['confidence']:.3f}  {' & '.join(s['predicted']) or '(none)'}")
    lines.append(f"plan confidence {r['confidence']:.4f}" + (" (time limit hit)" if r["timed_out"] else ""))
    return "\n".join(lines)
