"""``gentp gen-data pretrain`` and ``gentp gen-data explore``: check the config, run the shard
plan, write the preview and print a summary."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import click

from ..config import ExploreDataConfig, PretrainDataConfig
from ..paths import runs_dir
from .manifest import Manifest
from .schema import PREVIEW
from .shards import RunOptions, check_options, run_plan


def default_out(kind: str, tag: str, shard_of: tuple[int, int] | None) -> Path:
    """``runs/data/<kind>-<tag>`` (``-part<i>of<n>`` for one part of a split run)."""
    part = f"-part{shard_of[0]}of{shard_of[1]}" if shard_of else ""
    return runs_dir() / "data" / f"{kind}-{tag}{part}"


def run_gen_pretrain(cfg: PretrainDataConfig, preset: str, opts: RunOptions) -> tuple[Manifest, dict]:
    """Generate (or continue) a pretraining dataset into ``opts.out``."""
    from ..objects.library import load_library
    check_options(opts)
    cfg.validate()
    load_library().of_set(cfg.objects, "food")          # UserError for an unknown object set
    man, timing = run_plan("pretrain", cfg, preset, opts)
    _finish(man, opts, timing)
    return man, timing


def run_gen_explore(cfg: ExploreDataConfig, preset: str, opts: RunOptions) -> tuple[Manifest, dict]:
    """Generate (or continue) an exploration dataset into ``opts.out``."""
    from .explore import resolve
    check_options(opts)
    cfg = resolve(cfg.validate())
    man, timing = run_plan("explore", cfg, preset, opts)
    _finish(man, opts, timing)
    return man, timing


def with_out(opts: RunOptions, kind: str, tag: str) -> RunOptions:
    """``opts`` with the default output folder filled in."""
    return opts if opts.out else replace(opts, out=default_out(kind, tag, opts.shard_of))


def _finish(man: Manifest, opts: RunOptions, timing: dict) -> None:
    out = Path(opts.out)
    counts = man.counts()
    size = sum(r["bytes"] for r in man.records())
    items = ", ".join(f"{s} {n}" for s, n in counts["items"].items())
    unit = "frames" if man.kind == "pretrain" else "trajectories"
    state = "complete" if man.complete else "unfinished"
    click.echo(f"dataset: {out} ({man.kind}, {state}): {items} {unit} in {counts['shards']} shards, "
               f"{size / 1e6:.1f} MB")
    if timing["units"]:
        what = "frames" if man.kind == "pretrain" else "steps"
        click.echo(f"made {timing['units']} {what} in {timing['wall_s']:.1f} s "
                   f"({timing['units_per_s']:.2f} {what}/s, {opts.workers} worker{'s' * (opts.workers > 1)}"
                   f"{', Ray' if opts.backend.name == 'ray' else ''})")
    else:
        click.echo("nothing to do: every shard is already there")
    if man.complete and opts.preview and man.shard_of is None and (timing["units"] or not (out / PREVIEW).exists()):
        from ..viz.data_preview import write_preview
        from .reader import open_dataset
        path = write_preview(open_dataset(out, verify=False), out / PREVIEW)
        click.echo(f"preview: {path} (open with: rerun {path})")
