"""Running a dataset's shard plan: output folder checks, resume, ``--shard i/n``, worker
processes and the progress bar.

Shards are independent: shard ``k`` depends only on the config and its item range, and each
starts from a freshly built scene, so 1 or N workers (``spawn`` processes, one simulator each)
and any split across machines give byte-identical shards. The manifest is rewritten after
every finished shard; ``--resume`` keeps the finished shards (after checking their sha256),
deletes ``*.partial`` leftovers and redoes the rest.
"""

from __future__ import annotations

import importlib
import multiprocessing as mp
import os
import sys
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from ..backend import Backend, ray_map
from ..config import ExploreDataConfig, PretrainDataConfig
from ..errors import UserError
from ..provenance import git_revision, sha256_file
from .manifest import Manifest, ShardJob, load_manifest
from .schema import MANIFEST, PARTIAL

CONFIGS = {"pretrain": PretrainDataConfig, "explore": ExploreDataConfig}
MODULES = {"pretrain": "gentp_cli.data.pretrain", "explore": "gentp_cli.data.explore"}
UNITS = {"pretrain": "frame", "explore": "step"}


@dataclass(frozen=True)
class RunOptions:
    """How to run a plan (none of it changes the bytes of the shards)."""

    out: Path
    workers: int = 1
    shard_of: tuple[int, int] | None = None
    resume: bool = False
    preview: bool = True
    progress: bool = True
    backend: Backend = Backend()
    """local processes or a Ray cluster (:mod:`gentp_cli.backend`); the shards' bytes are the same."""


def check_options(opts: RunOptions) -> None:
    """UserError for a worker count below one."""
    if opts.workers < 1:
        raise UserError(f"--workers must be at least 1 (got {opts.workers})")
    opts.backend.validate()


def parse_shard(text: str | None) -> tuple[int, int] | None:
    """``"i/n"`` (0 <= i < n) -> (i, n); UserError otherwise."""
    if text is None:
        return None
    try:
        i, n = (int(v) for v in text.split("/"))
    except ValueError:
        raise UserError(f"--shard {text!r} must be 'i/n' with 0 <= i < n, e.g. 0/2") from None
    if not 0 <= i < n:
        raise UserError(f"--shard {text!r} must be 'i/n' with 0 <= i < n, e.g. 0/2")
    return i, n


def plan(kind: str, cfg: Any) -> list[ShardJob]:
    """The shard plan: pretrain splits train then val, explore one split of trajectories."""
    if kind == "pretrain":
        splits = {"train": cfg.train_frames, "val": cfg.val_frames}
    else:
        splits = {"train": cfg.trajectories * len(cfg.layouts)}
    jobs: list[ShardJob] = []
    for split, n in splits.items():
        for k, start in enumerate(range(0, n, cfg.shard_size)):
            jobs.append(ShardJob(split, k, start, min(start + cfg.shard_size, n), len(jobs)))
    return jobs


def units(kind: str, cfg: Any, job: ShardJob) -> int:
    """Progress units of a shard: frames, or skill steps."""
    return (job.stop - job.start) * (cfg.steps if kind == "explore" else 1)


def manifest_config(kind: str, cfg: Any) -> dict[str, Any]:
    """The config a manifest records: the dataset's config, and for exploration data the
    checksum of the task spec it explored (``spec_sha256``)."""
    out = cfg.to_dict()
    if kind == "explore":
        from ..sim.spec import spec_digest
        out["spec_sha256"] = spec_digest(cfg.task)
    return out


#: Config fields added since datasets were first written, with the value every dataset written
#: before had: a manifest without the field is the same dataset as one with that value.
ADDED_CONFIG = {"explore": {"skill_choice": "uniform", "target_choice": "uniform", "held_tilt": 0.0,
                            "start_flags": 0.0, "object_set": ""},
                "pretrain": {"pick_categories": ["food", "household", "towel"], "held_tilt": 0.0, "p_roof": 0.0}}


def prepare(kind: str, cfg: Any, preset: str, opts: RunOptions) -> Manifest:
    """The manifest to continue: a new one, or the folder's own when it is this dataset."""
    new = Manifest(kind=kind, config=manifest_config(kind, cfg), preset=preset, plan=plan(kind, cfg),
                   shard_of=opts.shard_of)
    out = Path(opts.out)
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out} is a file; give a folder for the dataset")
    if (out / MANIFEST).is_file():
        old = load_manifest(out)
        for key, value in ADDED_CONFIG.get(kind, {}).items():
            old.config.setdefault(key, value)
        diff = old.difference(new)
        if diff:
            raise UserError(f"{out} already holds a different dataset ({diff}); choose another --out or delete it")
        if old.complete:
            return old
        if not opts.resume:
            raise UserError(f"{out} holds an unfinished run of this dataset ({len(old.shards)}/"
                            f"{len(old.assigned())} shards); add --resume to continue it")
        _drop_bad_shards(old, out)
        for p in out.rglob(f"*{PARTIAL}"):
            p.unlink()
        rev = git_revision()
        if rev not in old.revisions[-1:]:
            print(f"gentp: note: resuming a run begun at revision {old.revisions[-1] if old.revisions else '?'} "
                  f"with revision {rev}; both are listed in the manifest", file=sys.stderr)
            old.revisions.append(rev)
        old.save(out)
        return old
    if out.exists() and any(out.iterdir()):
        raise UserError(f"{out} is not empty and holds no {MANIFEST}; choose a new or empty --out folder")
    new.revisions = [git_revision()]
    new.save(out)
    return new


def _drop_bad_shards(man: Manifest, out: Path) -> None:
    """Forget finished shards whose file is missing or differs from its sha256 (they are redone)."""
    for file, rec in list(man.shards.items()):
        path = out / file
        if not path.is_file() or path.stat().st_size != rec["bytes"] or sha256_file(path) != rec["sha256"]:
            print(f"gentp: note: shard {file} is missing or damaged; it will be made again", file=sys.stderr)
            del man.shards[file]


# ------------------------------------------------------------------------------------- workers
_QUEUE = None
_PARENT = None


def _init_worker(queue, parent: int) -> None:
    global _QUEUE, _PARENT
    _QUEUE, _PARENT = queue, parent


def _tick(n: int) -> None:
    if os.getppid() != _PARENT:      # the parent was killed: stop, leaving only a .partial file
        os._exit(1)
    _QUEUE.put(n)


def make_shard(kind: str, cfg_dict: dict, job: ShardJob, out: str, tick: Callable[[int], None] = _tick) -> dict:
    """Generate one shard into ``out/job.file`` (worker entry point); its manifest record."""
    cfg = CONFIGS[kind].from_dict(cfg_dict)
    module = importlib.import_module(MODULES[kind])
    return module.generate_shard(cfg, job.split, job.start, job.stop, Path(out) / job.file, tick)


def _no_tick(n: int) -> None:
    """Progress of a Ray task is reported when its shard is done, not per unit."""


def _finish(man: Manifest, job: ShardJob, record: dict, opts: RunOptions) -> None:
    """Record a finished shard with the backend and worker count that made it; save the manifest."""
    man.finish(job, {**record, "backend": opts.backend.name, "workers": opts.workers})
    man.save(opts.out)


def _run_ray(kind: str, cfg: Any, todo: list[ShardJob], opts: RunOptions, man: Manifest, bar) -> None:
    args = [(kind, cfg.to_dict(), job, str(opts.out), _no_tick) for job in todo]
    for i, record in ray_map(make_shard, args, opts.workers, opts.backend.address):
        _finish(man, todo[i], record, opts)
        bar.update(units(kind, cfg, todo[i]))


def _run_pool(kind: str, cfg: Any, todo: list[ShardJob], opts: RunOptions, man: Manifest, bar) -> None:
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    with ProcessPoolExecutor(max_workers=opts.workers, mp_context=ctx, initializer=_init_worker,
                             initargs=(queue, os.getpid())) as pool:
        futures = {pool.submit(make_shard, kind, cfg.to_dict(), job, str(opts.out)): job for job in todo}
        pending = set(futures)
        try:
            while pending:
                done, pending = wait(pending, timeout=0.25, return_when=FIRST_COMPLETED)
                while not queue.empty():
                    bar.update(queue.get())
                for fut in sorted(done, key=lambda f: futures[f].ordinal):
                    _finish(man, futures[fut], fut.result(), opts)
        except BaseException:
            for fut in pending:
                fut.cancel()
            raise
        while not queue.empty():
            bar.update(queue.get())


def run_plan(kind: str, cfg: Any, preset: str, opts: RunOptions) -> tuple[Manifest, dict]:
    """Make every unfinished shard of the plan; returns the manifest and timing."""
    from ..progress import bar as progress_bar
    check_options(opts)
    man = prepare(kind, cfg, preset, opts)
    todo = [j for j in man.assigned() if j.file not in man.shards]
    total = sum(units(kind, cfg, j) for j in man.assigned())
    left = sum(units(kind, cfg, j) for j in todo)
    t0 = time.perf_counter()
    with progress_bar(total=total, initial=total - left, unit=UNITS[kind], desc=f"gen-data {kind}",
              disable=not opts.progress or not todo, dynamic_ncols=True, smoothing=0.1) as bar:
        if opts.backend.name == "ray":
            _run_ray(kind, cfg, todo, opts, man, bar)
        elif opts.workers == 1 or len(todo) <= 1:
            for job in todo:
                _finish(man, job, make_shard(kind, cfg.to_dict(), job, str(opts.out), tick=bar.update), opts)
        else:
            _run_pool(kind, cfg, todo, opts, man, bar)
    wall = time.perf_counter() - t0
    return man, {"wall_s": wall, "units": left, "units_per_s": left / wall if left and wall > 0 else 0.0}
