"""The experiment chain: which steps the paper's protocol needs, and running them in order.

:func:`plan_chain` turns an :class:`ExperimentConfig` into steps (assets, datasets; then seed by
seed its pretraining and, per training task, every method's model followed at once by the evals of
the tasks planned with them; Fig. 6's subset models and their eval with ``fig6``, search time,
report); :func:`run_chain` runs the unfinished ones as ``gentp`` subprocesses (each its own process:
memory is returned, a crash stops the chain with the failing command line) and skips finished ones
(:func:`~.steps.is_done`).
Its log is ``<root>/chain.json`` (per step: done/ran/failed, wall time, command).
"""

from __future__ import annotations

import subprocess
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import click

from ..errors import UserError
from ..paths import assets_dir
from ..provenance import git_revision, now_iso, write_json
from ..plan.sampler_config import SamplerConfig
from ..report.results import SEARCH_TIME
from ..report.tables import SUCCESS_TABLES
from ..sim.spec import spec_digest
from .steps import Step, is_done, is_stale, set_aside

#: Methods in the paper's table order, and the representation each one starts from.
METHODS = ("ours", "ours-no-pre", "ours-no-seg", "daf", "daf-no-pre")
REPRESENTATION = {"ours": "hybrid", "daf": "hybrid", "ours-no-seg": "no-seg"}
TASKS = ("rearrangement", "cleaning", "cooking")
#: Cleaning is planned with the models trained on the Rearrangement exploration data (same kitchen).
TRAIN_TASK = {"cleaning": "rearrangement"}
OBJECT_SETS = ("seen", "unseen1", "unseen2", "unseen3")


@dataclass(frozen=True)
class ExperimentConfig:
    """What one reproduction runs (defaults per preset in :data:`EXPERIMENT_PRESETS`)."""

    preset: str
    root: Path
    tasks: tuple[str, ...] = TASKS
    methods: tuple[str, ...] = METHODS
    seeds: tuple[int, ...] = (0,)
    objects: tuple[str, ...] = OBJECT_SETS
    trials: int = 30
    workers: int = 1
    search_time: bool = True
    search_rollouts: int = 20
    search_time_limit: float = 1000.0
    plan_time_limit: float = 1000.0
    """Seconds per search in eval (the paper's 1000 s); a search that hits it is a failed trial."""
    partial: bool = False
    """Eval with ``--partial`` (beyond the paper): with no goal plan, execute the best partial plan and
    search again from the real observation (on in the debug and small presets: Ours on
    Rearrangement 0.30 vs 0.09 Seen without it, RESULTS.extra.md)."""
    reground: bool = False
    """Eval with ``--reground`` (beyond the paper; on in the debug and small presets): a later plan
    step whose pixel misses its target gets one chosen on the real observation."""
    effects: bool = False
    """Eval with ``--effects`` (beyond the paper; on in the debug and small presets): an atom a
    (skill, target) changed in at most 1% of its exploration steps keeps the parent's value. With
    ``reground``, Ours on Cooking (seed 0, 40 trials) goes from 0 to 20 successes (RESULTS.extra.md,
    twenty-eighth session)."""
    target_pairs: bool = False
    """Eval with ``--target-pairs`` (beyond the paper; on in the debug and small presets): a skill's
    relations between its target and a name it does not carry keep the parent's value where the
    data says they rarely change. Ours (floor-share data, seeds 0-1) on Rearrangement: 33 -> 40 of
    the same 60 episodes, the plans no longer stacking B on A to carry both (RESULTS.extra.md,
    thirty-second session)."""
    held_pairs: bool = False
    """Eval with ``--held-pairs`` (beyond the paper; on in the debug and small presets): a skill's
    relations between a held name and a name apart from its target (not it, not what it rests on or
    in) keep the parent's value where the data says they rarely change. The 24-epoch Ours on
    Rearrangement (seed 0): 21 -> 32 of the same 40 episodes, its plans no longer placing A "on B in
    the sink" to put it on the stove (RESULTS.extra.md, forty-third session)."""
    hand_state: bool = False
    """Eval with ``--hand-state`` (beyond the paper; on in the debug and small presets since the
    fifty-first session): at the search's root no ``InHand`` atom is true while the robot's gripper
    holds nothing, whatever the representation reads (plan/hand.py). Rearrangement, seed 1 (whose
    representation reads the towel as held on 25 of 30 start frames), the same 120 episodes: Ours
    13 -> 82, DAF 14 -> 88, none lost; seeds 0 and 2 unchanged trial for trial (RESULTS.extra.md,
    forty-eighth session)."""
    hand_full: bool = False
    """Eval with ``--hand-full`` (beyond the paper; on in the debug and small presets since the
    fifty-first session): at the search's root, while the gripper holds something and the
    representation reads nothing held, the role it finds most likely held is held (plan/hand.py), so
    a retry after a refused place does not begin with a pick.
    Cleaning, Ours seeds 0-2, the same 90 episodes: 14 -> 22, none lost (RESULTS.extra.md, fiftieth
    session)."""
    retries: int = 0
    """Eval with ``--retries`` (beyond the paper; 1 in the debug and small presets): after a skill the
    simulator reports failed, search again at once avoiding its pixel, this many times a trial, each
    adding a step to the budget. Ours (floor-share data, seeds 0-1) on Rearrangement: 35 -> 41 of the
    same 64 episodes (RESULTS.extra.md, thirty-first session)."""
    observed_masks: bool = False
    """Eval with the observed segmentation as Ours' candidate pixels where it still holds (gentp eval's
    default; beyond the paper; on in the debug and small presets). Off passes ``--predicted-masks``:
    f_seg gives every candidate, as in the paper. Ours w.o. seg never gets them (plan/sampler.py).
    Ours, seed 0, paired on 40 episodes: Rearrangement 17 with them vs 24 without, Cooking 19 vs 16
    (RESULTS.extra.md, thirty-sixth session)."""
    fig6: tuple[int, ...] = ()
    """Fig. 6's training-data sizes, trajectories per Cooking layout (empty: no Fig. 6 steps): every
    method x seed is also trained on the first N trajectories of each layout (``--per-layout N``)
    and evaluated on Cooking, Seen, into ``eval/cooking-fig6`` (the full-data models are the
    figure's "all" point; the tables leave these models out)."""
    held_tilt: float = 0.0
    """gen-data --held-tilt of every dataset (0: the hand points down while holding, as in every
    run before; training and eval read it off the data)."""
    backend: str = "local"
    """local or ray: passed to the gen-data and eval steps (the results do not depend on it)."""
    ray_address: str | None = None

    def backend_args(self) -> list[str]:
        """``--backend ... [--ray-address ...]`` for the steps that distribute work."""
        return ["--backend", self.backend, *(["--ray-address", self.ray_address] if self.ray_address else [])]


#: Per preset: training seeds, eval trials per (model, object set) and their search time limit,
#: search-time rollouts and limit. small evaluates the paper's 30 trials a cell (10 until the
#: forty-third session): the Rearrangement and Cleaning evals of 250 trials took 6 min on 2 cores.
EXPERIMENT_PRESETS = {
    "debug": {"seeds": (0,), "trials": 2, "search_rollouts": 2, "search_time_limit": 60.0, "plan_time_limit": 60.0,
              "partial": True, "reground": True, "effects": True, "target_pairs": True, "held_pairs": True,
              "hand_state": True, "hand_full": True, "retries": 1, "observed_masks": True},
    "small": {"seeds": (0,), "trials": 30, "search_rollouts": 10, "search_time_limit": 120.0,
              "plan_time_limit": 60.0, "partial": True, "reground": True, "effects": True, "target_pairs": True,
              "held_pairs": True, "hand_state": True, "hand_full": True, "retries": 1, "observed_masks": True},
    "paper": {"seeds": (0, 1, 2), "trials": 30, "search_rollouts": 20, "search_time_limit": 1000.0,
              "plan_time_limit": 1000.0, "partial": False, "reground": False, "effects": False,
              "target_pairs": False, "held_pairs": False, "hand_state": False, "hand_full": False, "retries": 0,
              "observed_masks": False},
}


PRESET_FIELDS = ("seeds", "trials", "search_rollouts", "search_time_limit", "plan_time_limit", "partial",
                 "reground", "effects", "target_pairs", "held_pairs", "hand_state", "hand_full", "retries",
                 "observed_masks")


def _gentp(*args: object) -> tuple[str, ...]:
    return tuple(str(a) for a in args)


def train_tasks(cfg: ExperimentConfig) -> list[str]:
    """The tasks whose exploration data the chosen tasks need (cleaning -> rearrangement)."""
    out: list[str] = []
    for t in cfg.tasks:
        d = TRAIN_TASK.get(t, t)
        if d not in out:
            out.append(d)
    if cfg.search_time and "rearrangement" not in out:
        out.append("rearrangement")
    return out


def model_dir(cfg: ExperimentConfig, task: str, method: str, seed: int, per_layout: int = 0) -> Path:
    """Where the chain trains ``method`` (seed ``seed``) on ``task``'s exploration data (on its
    first ``per_layout`` trajectories per layout when > 0)."""
    return cfg.root / "train" / f"{task}-{method}{f'-per{per_layout}' if per_layout else ''}-s{seed}"


def _tilt_args(cfg: ExperimentConfig) -> tuple:
    """``--held-tilt`` for the data commands when the run sets one."""
    return ("--held-tilt", cfg.held_tilt) if cfg.held_tilt else ()


def pretrain_data_config(preset: str, **overrides) -> dict:
    """The config fields a finished pretraining dataset of ``preset`` must have (with ``overrides``),
    so that a preset's scene settings changing (e.g. ``p_roof``) makes the frames stale."""
    from ..config import PRETRAIN_PRESETS
    return {**PRETRAIN_PRESETS[preset].to_dict(), **overrides}


def _pretrain_data_steps(cfg: ExperimentConfig, p: str, w: int) -> list[Step]:
    """The pretraining frames (Seen, and Unseen 1 for validation) every representation is trained on;
    none when no chosen method starts from a pretrained representation (the w.o. pre baselines)."""
    if not any(m in REPRESENTATION for m in cfg.methods):
        return []
    d, tilt = cfg.root / "data", _tilt_args(cfg)
    return [Step("data: pretraining frames (seen)", "data", _gentp("gen-data", "pretrain", "--preset", p, "--out",
                 d / "pretrain", "--workers", w, "--no-preview", *tilt, *cfg.backend_args()), d / "pretrain",
                 {**pretrain_data_config(p, held_tilt=cfg.held_tilt), "kind": "pretrain", "preset": p},
                 resume_flag=True),
            Step("data: pretraining frames (unseen1, validation)", "data",
                 _gentp("gen-data", "pretrain", "--preset", p, "--objects", "unseen1", "--train-frames", 0, "--out",
                        d / "pretrain-unseen1", "--workers", w, "--no-preview", *tilt, *cfg.backend_args()),
                 d / "pretrain-unseen1",
                 {**pretrain_data_config(p, held_tilt=cfg.held_tilt, objects="unseen1", train_frames=0),
                  "kind": "pretrain", "preset": p}, resume_flag=True)]


def _explore_step(cfg: ExperimentConfig, p: str, w: int, task: str) -> Step:
    """The exploration dataset of ``task`` (random skills) its transition models are trained on."""
    d, tilt = cfg.root / "data", _tilt_args(cfg)
    return Step(f"data: exploration ({task})", "data", _gentp("gen-data", "explore", "--preset", p, "--task", task,
                "--out", d / f"explore-{task}", "--workers", w, "--no-preview", *tilt, *cfg.backend_args()),
                d / f"explore-{task}",
                {"kind": "explore", "preset": p, "task": task, "spec_sha256": spec_digest(task),
                 "held_tilt": cfg.held_tilt}, resume_flag=True)


def _rep_dir(cfg: ExperimentConfig, kind: str, seed: int) -> Path:
    return cfg.root / "train" / f"rep-{kind}-s{seed}"


def preset_hyperparameters(kind: str, preset: str) -> dict:
    """The training fields a finished model of ``preset`` must have (``kind``: pretrain or transition);
    run-only fields (threads, device, recording, seed) are left out."""
    from ..train.config import PRETRAIN_PRESETS, TRANSITION_PRESETS
    table = PRETRAIN_PRESETS if kind == "pretrain" else TRANSITION_PRESETS
    return {k: v for k, v in table[preset].to_dict().items() if k not in ("threads", "device", "record", "seed")}


def _transition_step(cfg: ExperimentConfig, p: str, task: str, method: str, seed: int, per_layout: int = 0) -> Step:
    """Train ``method`` (seed ``seed``) on ``task``'s exploration data (``per_layout`` > 0: on the
    first that many trajectories of each layout)."""
    out = model_dir(cfg, task, method, seed, per_layout)
    rep = (["--rep", _rep_dir(cfg, REPRESENTATION[method], seed)] if method in REPRESENTATION else [])
    subset = ["--per-layout", per_layout] if per_layout else []
    size = f", {per_layout} per layout" if per_layout else ""
    return Step(f"train: {method} on {task} (seed {seed}{size})", "model",
                _gentp("train", "transition", "--preset", p, "--data", cfg.root / "data" / f"explore-{task}",
                       "--method", method, "--seed", seed, *rep, *subset, "--out", out), out,
                {**preset_hyperparameters("transition", p), "kind": "transition", "method": method, "preset": p,
                 "seed": seed, "task": task, **({"per_layout": per_layout} if per_layout else {})},
                resume_flag=True)


def _rep_steps(cfg: ExperimentConfig, p: str, seed: int) -> list[Step]:
    """The representations the methods start from, pretrained with ``seed``."""
    d = cfg.root / "data"
    steps = []
    for kind in sorted({REPRESENTATION[m] for m in cfg.methods if m in REPRESENTATION}):
        out = _rep_dir(cfg, kind, seed)
        steps.append(Step(f"train: representation {kind} (seed {seed})", "model",
                          _gentp("train", "pretrain", "--preset", p, "--data", d / "pretrain", "--unseen",
                                 d / "pretrain-unseen1", "--seed", seed, "--out", out,
                                 *(["--no-seg"] if kind == "no-seg" else [])), out,
                          {**preset_hyperparameters("pretrain", p),
                           "kind": "representation", "method": kind, "preset": p, "seed": seed},
                          resume_flag=True))
    return steps


def _seed_steps(cfg: ExperimentConfig, p: str, w: int) -> list[Step]:
    """Seed by seed: its representations, then per training task every method's model and at once
    the evals of the tasks planned with them (Cleaning with Rearrangement's), so that a long run
    fills whole tables one seed at a time instead of evaluating nothing until every seed is trained.
    A task's exploration data comes right before the first models trained on it, so that the first
    task's table does not wait for the other tasks' data.
    The evals of one task share a results folder (``eval/<task>``), each seed adding its trials."""
    steps = []
    for i, seed in enumerate(cfg.seeds):
        steps += _rep_steps(cfg, p, seed)
        for data_task in train_tasks(cfg):
            steps += [_explore_step(cfg, p, w, data_task)] if i == 0 else []
            steps += [_transition_step(cfg, p, data_task, m, seed) for m in cfg.methods]
            steps += _eval_steps(cfg, seed, [t for t in cfg.tasks if TRAIN_TASK.get(t, t) == data_task])
    return steps


def table_objects(task: str, objects: tuple[str, ...]) -> tuple[str, ...]:
    """The object sets of ``objects`` that the task's table has rows for (Cleaning: Seen only)."""
    rows = next(r for _, t, _, _, r in SUCCESS_TABLES if t == task)
    return tuple(o for o in objects if o in rows)


def _eval_steps(cfg: ExperimentConfig, seed: int, tasks: list[str]) -> list[Step]:
    """The eval of every method's ``seed`` model on each of ``tasks`` (their tables' object sets)."""
    steps = []
    for task in tasks:
        objects = table_objects(task, cfg.objects)
        if objects:
            models = [(m, model_dir(cfg, TRAIN_TASK.get(task, task), m, seed)) for m in cfg.methods]
            steps.append(_eval_step(cfg, task, models, objects, cfg.root / "eval" / task, f"seed {seed}"))
    return steps


def _fig6_steps(cfg: ExperimentConfig, p: str) -> list[Step]:
    """With ``cfg.fig6``: every method x seed trained on each size's subset of the Cooking data, and
    their eval on Cooking, Seen (Fig. 6; the full-data models' trials in eval/cooking are its "all")."""
    if not cfg.fig6 or "cooking" not in cfg.tasks:
        return []
    trains = [_transition_step(cfg, p, "cooking", m, s, n) for n in cfg.fig6 for m in cfg.methods for s in cfg.seeds]
    models = [(m, model_dir(cfg, "cooking", m, s, n)) for n in cfg.fig6 for m in cfg.methods for s in cfg.seeds]
    return trains + [_eval_step(cfg, "cooking", models, ("seen",), cfg.root / "eval" / "cooking-fig6",
                                f"Fig. 6, {','.join(map(str, cfg.fig6))} per layout")]


def _eval_step(cfg: ExperimentConfig, task: str, models: list[tuple[str, Path]], objects: tuple[str, ...],
               out: Path, what: str = "") -> Step:
    """``gentp eval`` of ``models`` ((method, checkpoint) pairs) on ``task`` into ``out``."""
    from ..plan.evaluate import trial_id          # torch: imported only when the chain is planned
    ids = [trial_id(m, ck, o, ep) for m, ck in models for o in objects for ep in range(cfg.trials)]
    args = ["eval", "--task", task, *[a for _, ck in models for a in ("--model", ck)], "--objects",
            ",".join(objects), "--trials", cfg.trials, "--workers", cfg.workers, "--time-limit", cfg.plan_time_limit,
            *[f"--{k.replace('_', '-')}" for k in ("partial", "reground", "effects", "target_pairs", "held_pairs",
                                                   "hand_state", "hand_full")
              if getattr(cfg, k)],
            *(["--retries", cfg.retries] if cfg.retries else []),
            *([] if cfg.observed_masks else ["--predicted-masks"]), *cfg.backend_args(), "--out", out]
    sampler = SamplerConfig(effects=cfg.effects, target_pairs=cfg.target_pairs, held_pairs=cfg.held_pairs,
                            hand_state=cfg.hand_state, hand_full=cfg.hand_full,
                            observed_masks=cfg.observed_masks)
    settings = {"sampler": asdict(sampler), "merge": True, "beam": 0,
                "time_limit": float(cfg.plan_time_limit), "replan": False,
                "partial": cfg.partial, "reground": cfg.reground,
                "retries": cfg.retries}                                 # gentp eval's defaults but these
    return Step(f"eval: {task}{f' ({what})' if what else ''} ({len(models)} model(s) x {len(objects)} object "
                f"set(s) x {cfg.trials} trials)", "eval", _gentp(*args), out, {"ids": ids, "settings": settings})


def _search_time_step(cfg: ExperimentConfig) -> list[Step]:
    if not cfg.search_time or "ours" not in cfg.methods:
        return []
    out = cfg.root / "search_time"
    ck = model_dir(cfg, "rearrangement", "ours", cfg.seeds[0])
    return [Step("eval: search time (rearrangement, pruned vs pixel-wise)", "search_time",
                 _gentp("eval", "search-time", "--model", ck, "--rollouts", cfg.search_rollouts, "--time-limit",
                        cfg.search_time_limit, "--out", out), out,
                 {"rollouts": cfg.search_rollouts, "time_limit": cfg.search_time_limit, "model": str(ck)})]


def _report_steps(cfg: ExperimentConfig) -> list[Step]:
    rep = cfg.root / "report"
    timed = (cfg.search_time and "ours" in cfg.methods) or (cfg.root / "search_time" / SEARCH_TIME).is_file()
    results = [a for r in ("eval", "search_time") for a in ("--results", cfg.root / r) if r == "eval" or timed]
    return [Step("report: tables I-IV", "report", _gentp("report", "tables", *results, "--vs-paper", "--out",
                                                          rep / "tables.md"), rep),
            Step("report: the paper's claims", "report", _gentp("report", "claims", "--results", cfg.root / "eval",
                                                                 "--out", rep / "claims.md"), rep),
            Step("report: success by instance and layout", "report",
                 _gentp("report", "breakdown", "--results", cfg.root / "eval", "--out", rep / "breakdown.md"), rep),
            Step("report: figures", "report", _gentp("report", "figures", *results, "--out", rep / "figures"), rep)]


def plan_chain(cfg: ExperimentConfig) -> list[Step]:
    """Every step of the experiment, in the order they must run."""
    unknown = [t for t in cfg.tasks if t not in TASKS] + [m for m in cfg.methods if m not in METHODS]
    if unknown:
        raise UserError(f"unknown task/method {', '.join(unknown)}; tasks: {', '.join(TASKS)}; "
                        f"methods: {', '.join(METHODS)}")
    bad = [o for o in cfg.objects if o not in OBJECT_SETS]
    if bad:
        raise UserError(f"unknown object set {', '.join(bad)}; valid: {', '.join(OBJECT_SETS)}")
    if not cfg.seeds or cfg.trials < 1 or cfg.workers < 1:
        raise UserError("--seeds needs at least one seed, --trials and --workers at least 1")
    p, w = cfg.preset, cfg.workers
    assets = [Step("assets: object library", "assets", ("assets", "build"), assets_dir())]
    return (assets + _pretrain_data_steps(cfg, p, w) + _seed_steps(cfg, p, w) + _fig6_steps(cfg, p)
            + _search_time_step(cfg) + _report_steps(cfg))


def gentp_command(args: list[str]) -> list[str]:
    """The argv that runs ``gentp <args>`` with this interpreter (works without the console script)."""
    return [sys.executable, "-c", "from gentp_cli.cli import run; run()", *args]


def run_chain(steps: list[Step], root: Path, dry_run: bool = False) -> list[dict]:
    """Run the unfinished steps in order; returns (and writes to ``root/chain.json``) one record per step.

    A failing step stops the chain with a UserError naming the command to rerun by hand."""
    log: list[dict] = []
    t_all = time.perf_counter()

    def save() -> None:
        if not dry_run:
            write_json(Path(root) / "chain.json", {"revision": git_revision(), "updated_at": now_iso(),
                                                   "wall_s": round(time.perf_counter() - t_all, 1), "steps": log})

    for i, step in enumerate(steps, 1):
        head = f"[{i}/{len(steps)}] {step.name}"
        if is_done(step):
            click.echo(f"{head}: done (skipped; {step.out})")
            log.append({"step": step.name, "status": "done", "out": str(step.out)})
            continue
        stale = is_stale(step)
        if stale:
            if dry_run:
                click.echo(f"{head}: {step.out} was made with other settings or data; it would be set aside")
            else:
                click.echo(f"{head}: {step.out} was made with other settings or data; set aside as "
                           f"{set_aside(step.out)}")
        argv = step.argv(fresh=stale)
        click.echo(f"{head}: {'would run' if dry_run else 'running'}: gentp {' '.join(argv)}", err=False)
        if dry_run:
            log.append({"step": step.name, "status": "todo", "command": ["gentp", *argv]})
            continue
        t0 = time.perf_counter()
        proc = subprocess.run(gentp_command(argv))
        rec = {"step": step.name, "status": "ran" if proc.returncode == 0 else "failed", "out": str(step.out),
               "command": ["gentp", *argv], "wall_s": round(time.perf_counter() - t0, 1)}
        log.append(rec)
        save()
        if proc.returncode:
            raise UserError(f"step '{step.name}' failed (exit {proc.returncode}); rerun it alone with: "
                            f"gentp {' '.join(argv)}  (then rerun this command to continue the chain)")
        if step.kind != "report" and not is_done(step):
            raise UserError(f"step '{step.name}' ended but {step.out} does not hold what it should; "
                            f"see its output above")
    save()
    return log
