"""``gentp eval`` (success over methods x seeds x trials x object sets) and ``gentp eval
search-time`` (the appendix's search-time protocol).

Results folder of ``gentp eval``: ``trials.jsonl`` (one JSON line per finished trial: id, method,
training seed, objects, episode seed, success, plan, planning time, nodes expanded, model
evaluations, the executed steps and the true atoms after them, the search settings, the model's
weights checksum, the episode's object instance per role and its layout; resumable: finished ids are skipped, unless the model
has been retrained in its folder since or the trial searched with other settings (sampler,
merge, beam, time limit, replan, partial, narrow, reground, retries): those trials move to ``trials.stale.jsonl`` and rerun),
``summary.json`` (success mean/std over the training seeds, per (task, method, objects)) and
``config.json``.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Iterable

import click

from ..backend import Backend, ray_map
from ..errors import UserError
from ..provenance import atomic_write_text, git_revision, now_iso, read_jsonl, write_json
from ..train.checkpoint import model_digest
from .hand import grasp_state
from .object_sets import EXPLORED, check_object_set, episode_objects, explored_instances
from .planner import SearchConfig, load_planner_model, plan_from_frame, step_rows
from .sampler import SamplerConfig

#: Rearrangement goals that need 1..5 plan steps (pick / place per object; the 5th picks the towel).
SEARCH_TIME_GOALS = {1: "InHand(A)", 2: "OnTop(A, stove)", 3: "OnTop(A, stove) & InHand(B)",
                     4: "OnTop(A, stove) & OnTop(B, sink)", 5: "OnTop(A, stove) & OnTop(B, sink) & InHand(towel)"}


@dataclass(frozen=True)
class EvalConfig:
    """`gentp eval`: success of each checkpoint (one per method and training seed) on the task's goal."""

    task: str
    models: tuple[Path, ...]
    objects: tuple[str, ...] = ("seen",)
    trials: int = 30
    seed: int = 0
    out: Path | None = None
    workers: int = 1
    replan: bool = False
    sampler: SamplerConfig = field(default_factory=SamplerConfig)
    merge: bool = True
    time_limit: float = 1000.0
    backend: Backend = field(default_factory=Backend)
    """local processes or Ray tasks (one trial each); the trial records are the same."""
    beam: int = 0
    """Nodes kept per search level (0: all)."""
    partial: bool = False
    """When no plan reaches the goal, execute the best partial plan and search again (closed_loop.py)."""
    narrow: bool = True
    """Skip the (skill, target) pairs that cannot reach the goal in the steps left (SearchConfig.narrow, .lookahead)."""
    reground: bool = False
    """A later step whose pixel misses its target gets one chosen on the real observation (plan/reground.py)."""
    retries: int = 0
    """After a failed skill search again at once, avoiding its pixel, this many times per trial (closed_loop.py)."""


_CACHE: dict[str, Any] = {}


def _env(task: str, objects: str | list[str], held_tilt: float):
    key = f"env/{task}/{objects}/{held_tilt}"
    if key not in _CACHE:
        from ..sim.oracle_bench import make_env
        _CACHE[key] = make_env(task, objects, held_tilt=held_tilt)
    return _CACHE[key]


def run_trial(job: dict) -> dict[str, Any]:
    """One episode: reset, plan the task's goal, execute; the trial's JSON record."""
    from ..sim.episode import reset_episode
    from ..sim.spec import load_spec
    from ..symbols import parse_goal
    from .closed_loop import execute_or_replan, rows_to_execute
    spec = load_spec(job["task"])
    names, goal = list(spec.names), parse_goal(job["goal"], spec.names)
    mkey = f"model/{job['model']}"
    if mkey not in _CACHE:
        _CACHE[mkey] = load_planner_model(Path(job["model"]), job["task"], len(names))
    lm = _CACHE[mkey]
    okey = f"objects/{job['model']}/{job['objects']}"          # read once per worker, not every trial
    if okey not in _CACHE:
        _CACHE[okey] = episode_objects(job["objects"], lm)
    env = _env(job["task"], _CACHE[okey], lm.held_tilt)
    reset_episode(env, job["episode"])
    frame = env.observe()
    narrow = bool(job.get("narrow", True))
    scfg, search = SamplerConfig(**job["sampler"]), SearchConfig(spec.max_plan_depth, job["merge"], job["time_limit"],
                                                             job.get("beam", 0), narrow=narrow, lookahead=narrow)
    res, _ = plan_from_frame(lm, frame, names, goal, scfg, search, job["episode"], n_roles=len(spec.roles),
                             holding=grasp_state(env))
    rows = step_rows(res, names, frame, lm.model.param_kind)
    rec = dict(job)                        # what was run: ids, checksums, revision, goal, settings
    rec.update({"instances": {role: inst.name for role, inst in env.assignment.items()}, "layout": env.layout.name,
                "held_tilt": lm.held_tilt, "found": res.found, "plan": rows, "planning_s": res.seconds, "nodes_expanded": res.nodes_expanded,
                "nodes_bounded": res.bounded, "model_evaluations": res.evaluations, "timed_out": res.timed_out,
                "success": False})
    partial = bool(job.get("partial", False))
    if res.found or job["replan"] or partial:
        todo = rows_to_execute(res, names, frame, lm.model.param_kind, partial)
        if not res.found and partial:
            rec["partial_plan"] = todo
        ns = type("C", (), {"replan": job["replan"], "partial": partial, "reground": bool(job.get("reground", False)),
                            "retries": int(job.get("retries", 0)), "sampler": scfg, "seed": job["episode"]})
        ex = execute_or_replan(env, lm, names, goal, todo, ns, search, [], len(spec.roles))
        rec.update({"success": ex["success"], "execution": ex["steps"], "final_true_atoms": ex["final_true_atoms"],
                    "replans": ex.get("replans", 0), "regrounded": ex.get("regrounded", 0),
                    "retried": ex.get("retried", 0)})
    return rec


def trial_id(method: str, model: Path, objects: str, episode: int) -> str:
    """A trial's id; it names the model folder by its absolute path, so a folder given relatively
    or absolutely resumes the same trials (the chain expects these ids too)."""
    return f"{method}|{Path(model).resolve()}|{objects}|{episode}"


#: What a job names besides its search settings (:data:`SETTINGS`): a trial record holds these too.
JOB_FIELDS = ("id", "task", "spec_sha256", "sim_sha256", "revision", "preset", "goal", "model", "model_sha256",
              "method", "train_seed", "per_layout", "objects", "episode")


def job_of_trial(trial: dict, **settings: Any) -> dict:
    """The job that reruns a trial record, with some search ``settings`` changed."""
    return {**{k: trial[k] for k in JOB_FIELDS + SETTINGS if k in trial}, **settings}


def trial_jobs(cfg: EvalConfig, goal: str) -> list[dict]:
    """One job per (model, object set, episode), named by :func:`trial_id`.

    Ordered episode by episode, and within one by object set, then model: a run stopped part way
    (or still running) holds about as many trials of every cell, so its partial tables compare
    like with like (each worker builds one scene per object set once, as before)."""
    from ..provenance import git_revision
    from ..sim.code_digest import sim_digest
    from ..sim.spec import load_spec, spec_digest
    n = len(load_spec(cfg.task).names)
    for objs in cfg.objects:
        check_object_set(objs)
    models = [_model_fields(Path(given).resolve(), cfg, n) for given in cfg.models]
    common = {"task": cfg.task, "spec_sha256": spec_digest(cfg.task), "sim_sha256": sim_digest(),
              "revision": git_revision(), "goal": goal, **search_settings(cfg)}
    return [{"id": trial_id(mf["method"], Path(mf["model"]), objs, ep), **common, **mf, "objects": objs,
             "episode": ep}
            for ep in range(cfg.seed, cfg.seed + cfg.trials) for objs in cfg.objects for mf in models]


def _model_fields(m: Path, cfg: EvalConfig, n_names: int) -> dict[str, Any]:
    """What a trial records of the checkpoint ``m`` (fails early on a foreign checkpoint, or on one
    whose exploration data is not here when ``cfg`` evaluates the explored objects)."""
    lm = load_planner_model(m, cfg.task, n_names)
    if EXPLORED in cfg.objects:
        explored_instances(lm)
    train = lm.config.get("train", {})
    return {"preset": lm.config.get("preset", "unknown"), "model": str(m), "model_sha256": model_digest(m),
            "method": lm.method, "train_seed": int(train.get("seed", 0)),
            "per_layout": int(train.get("per_layout", 0) or 0)}


def read_trials(path: Path) -> list[dict]:
    """The finished trials of a ``trials.jsonl`` (a torn last line is ignored)."""
    return read_jsonl(path)


def _spec_digest(task: str) -> str | None:
    """The current sha256 of a task's spec file (None for a task not in tasks/ here)."""
    from ..errors import UserError
    from ..sim.spec import spec_digest
    try:
        return spec_digest(task)
    except (UserError, OSError):
        return None


def current_trials(trials: Iterable[dict]) -> list[dict]:
    """The trials whose model folder still holds the weights they ran with (``model_sha256``), whose
    task spec is still the one they ran in (``spec_sha256``) and whose simulator code is this one
    (``sim_sha256``, sim/code_digest.py).

    A model retrained in the same folder, a task spec edited since (other placements, another
    goal) or an edited simulator (the skills' routes, physics) makes the old trials stale: they are
    neither counted as done nor summarized. Trials written before a checksum was recorded, and
    trials whose model folder or spec is not here (results copied without their checkpoints), are
    kept: nothing contradicts them."""
    from ..sim.code_digest import sim_digest
    models: dict[str, str | None] = {}
    specs: dict[str, str | None] = {}
    out = []
    for t in trials:
        if t.get("sim_sha256") not in (None, sim_digest()):
            continue
        want = t.get("model_sha256")
        if want is not None:
            m = t.get("model", "")
            if m not in models:
                models[m] = model_digest(Path(m))
            if models[m] is not None and models[m] != want:
                continue
        want = t.get("spec_sha256")
        if want is not None:
            task = str(t.get("task", ""))
            if task not in specs:
                specs[task] = _spec_digest(task)
            if specs[task] is not None and specs[task] != want:
                continue
        out.append(t)
    return out


#: What a trial records of how it searched; a trial run with other settings is not this eval's.
SETTINGS = ("sampler", "merge", "beam", "time_limit", "replan", "partial", "narrow", "reground", "retries")


def search_settings(cfg: EvalConfig) -> dict[str, Any]:
    """The search settings an eval's trials run with (as recorded in each trial)."""
    return {"sampler": asdict(cfg.sampler), "merge": cfg.merge, "beam": cfg.beam, "time_limit": cfg.time_limit,
            "replan": cfg.replan, "partial": cfg.partial, "narrow": cfg.narrow, "reground": cfg.reground,
            "retries": cfg.retries}


#: Sampler settings added after trials were first recorded, with the value every earlier trial ran with.
ADDED_SAMPLER_SETTINGS = {"effects": False, "frame": False, "occlusion": False, "goal_central": False,
                          "target_frame": False, "target_pairs": False, "held_pairs": False,
                          "hand_state": False, "hand_full": False}
#: Search settings added after trials were first recorded, likewise; except ``narrow``: trials from
#: before the narrowing searched every pair, but narrowing returns the same plans (plan/search.py), so
#: they count as narrowed.
ADDED_SETTINGS = {"partial": False, "narrow": True, "reground": False, "retries": 0}


def recorded_settings(trial: dict) -> dict:
    """``trial`` with the settings added since it was recorded filled in with the values it ran with
    (unchanged for a trial from before any setting was recorded: it has no ``sampler``)."""
    if not isinstance(trial.get("sampler"), dict):
        return trial
    return {**ADDED_SETTINGS, **trial, "sampler": {**ADDED_SAMPLER_SETTINGS, **trial["sampler"]}}


def same_settings(trial: dict, settings: dict[str, Any]) -> bool:
    """Did ``trial`` search with ``settings``? A trial from before the settings were recorded did not.
    Settings added since either side was recorded count at the value everything before them ran with."""
    trial = recorded_settings(trial)
    settings = recorded_settings({**ADDED_SETTINGS, **settings})
    return all(trial.get(k) == settings[k] for k in SETTINGS)


def summarize(trials: Iterable[dict]) -> dict[str, Any]:
    """<preset>.<task>.<method>.<objects> -> mean/std over training seeds of the per-seed success rate.

    A training seed whose trials come from more than one model folder (say, one method and seed
    trained on two datasets) is pooled into one rate: the entry then lists those folders under
    ``"pooled"`` (seed -> folders), so that a table built from it can say so."""
    groups: dict[tuple, dict[int, list[bool]]] = {}
    folders: dict[tuple, dict[int, set[str]]] = {}
    for t in trials:
        key = (t.get("preset", "unknown"), t["task"], t["method"], t["objects"])
        groups.setdefault(key, {}).setdefault(t["train_seed"], []).append(t["success"])
        folders.setdefault(key, {}).setdefault(t["train_seed"], set()).add(str(t.get("model", "")))
    out = {}
    for (preset, task, method, objs), seeds in sorted(groups.items()):
        rates = [sum(v) / len(v) for v in seeds.values()]
        mean = sum(rates) / len(rates)
        std = math.sqrt(sum((r - mean) ** 2 for r in rates) / len(rates))
        entry: dict[str, Any] = {"mean": mean, "std": std, "seeds": len(rates),
                                 "trials": sum(len(v) for v in seeds.values())}
        pooled = {str(s): sorted(m) for s, m in sorted(folders[(preset, task, method, objs)].items()) if len(m) > 1}
        if pooled:
            entry["pooled"] = pooled
        out[f"{preset}.{task}.{method}.{objs}"] = entry
    return out


def run_eval(cfg: EvalConfig) -> dict[str, Any]:
    """Run every unfinished trial (``workers`` spawned processes), append to trials.jsonl, summarize."""
    from ..sim.spec import check_goal, load_spec
    from .run import warn_coverage
    if cfg.trials < 1 or cfg.workers < 1:
        raise UserError("--trials and --workers must be at least 1")
    cfg.backend.validate()
    spec, goal = check_goal(cfg.task, load_spec(cfg.task).goal)
    warn_coverage(spec)
    out = Path(cfg.out or Path("runs") / "eval" / f"{cfg.task}-{time.strftime('%Y%m%d-%H%M%S')}")
    out.mkdir(parents=True, exist_ok=True)
    path = out / "trials.jsonl"
    trials = read_trials(path)
    all_jobs, settings = trial_jobs(cfg, str(goal)), search_settings(cfg)
    ours = {j["id"] for j in all_jobs}
    kept = [t for t in current_trials(trials) if t.get("id") not in ours or same_settings(t, settings)]
    if len(kept) < len(trials):
        kept_ids = {id(t) for t in kept}
        stale = [t for t in trials if id(t) not in kept_ids]
        with (out / "trials.stale.jsonl").open("a") as fh:
            fh.writelines(json.dumps(t) + "\n" for t in stale)
        atomic_write_text(path, "".join(json.dumps(t) + "\n" for t in kept))
        click.echo(f"{len(stale)} trial(s) of models since retrained in their folders, of a task spec or "
                   f"simulator since edited, or run with other search settings, moved to trials.stale.jsonl")
    done = {t["id"] for t in kept}
    jobs = [j for j in all_jobs if j["id"] not in done]
    write_json(out / "config.json", {"task": cfg.task, "goal": str(goal), "models": [str(m) for m in cfg.models],
                                     "objects": list(cfg.objects), "trials": cfg.trials, "seed": cfg.seed,
                                     **search_settings(cfg),
                                     "backend": cfg.backend.name, "workers": cfg.workers, "revision": git_revision(), "written_at": now_iso()})
    click.echo(f"{len(done)} trial(s) done, {len(jobs)} to run in {out}")
    with path.open("a") as fh:
        for rec in _map(jobs, cfg.workers, cfg.backend):
            fh.write(json.dumps(rec) + "\n")
            fh.flush()
            click.echo(f"{rec['id']}: {'success' if rec['success'] else 'fail'} "
                       f"({'plan' if rec['found'] else 'no plan'}, {rec['planning_s']:.2f} s)")
    summary = summarize(read_trials(path))
    write_json(out / "summary.json", summary)
    for k, v in summary.items():
        click.echo(f"success.{k}: {v['mean']:.3f} +- {v['std']:.3f} ({v['seeds']} seed(s), {v['trials']} trials)")
        for seed, models in v.get("pooled", {}).items():
            click.echo(f"  note: training seed {seed} pools {len(models)} model folders ({', '.join(models)}); "
                       f"give them separate --out folders to compare them", err=True)
    return summary


def _map(jobs: list[dict], workers: int, backend: Backend):
    if backend.name == "ray":
        yield from (rec for _, rec in ray_map(run_trial, [(j,) for j in jobs], workers, backend.address))
        return
    if workers == 1 or len(jobs) <= 1:
        yield from map(run_trial, jobs)
        return
    import multiprocessing as mp
    import os
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    with mp.get_context("spawn").Pool(workers, initializer=_share_cores, initargs=(max(1, cores // workers),)) as pool:
        yield from pool.imap_unordered(run_trial, jobs)


def _share_cores(threads: int) -> None:
    """Worker start-up: torch uses ``threads`` CPU threads ($GENTP_THREADS wins), not every core
    in every worker (which makes parallel searches slower than serial ones)."""
    import os
    import torch
    torch.set_num_threads(int(os.environ.get("GENTP_THREADS", "0") or 0) or threads)
