"""``gentp quickstart``: the whole pipeline on the ``debug`` preset for Cooking, in minutes.

The same chain as ``gentp experiment reproduce`` (one method, one seed, seen objects), then a
plan for ``Cooked(food) & OnTop(food, bowl)`` executed in the simulator and recorded, then the
tables so far. Resumable like the chain: a second run only replans.
"""

from __future__ import annotations

import subprocess
import time
from pathlib import Path

import click

from ..errors import UserError
from ..paths import runs_dir
from .chain import ExperimentConfig, gentp_command, model_dir, plan_chain, run_chain

GOAL = "Cooked(food) & OnTop(food, bowl)"


def quickstart_config(root: Path, workers: int = 1) -> ExperimentConfig:
    """The debug-preset chain of the quickstart: Cooking, Ours, seed 0, seen objects, 2 trials."""
    return ExperimentConfig("debug", Path(root), tasks=("cooking",), methods=("ours",), seeds=(0,),
                            objects=("seen",), trials=2, workers=workers, search_time=False)


def cooking_table(markdown: str) -> str:
    """The Table III section (Cooking) of ``gentp report tables`` markdown output."""
    start = markdown.find("### Table III")
    if start < 0:
        return markdown
    end = markdown.find("### Table", start + 5)
    return markdown[start:end if end > 0 else None].rstrip() + "\n"


def run_quickstart(root: Path | None = None, workers: int = 1, seed: int = 0) -> dict:
    """Run the chain, plan + execute + record the quickstart goal, print tables; returns paths and times."""
    t0 = time.perf_counter()
    cfg = quickstart_config(Path(root or runs_dir() / "quickstart"), workers)
    steps = plan_chain(cfg)
    tables = [s for s in steps if s.kind == "report"]
    run_chain([s for s in steps if s.kind != "report"], cfg.root)
    plan_out = cfg.root / "plan"
    ck = model_dir(cfg, "cooking", "ours", 0)
    click.echo(f"\n== plan for {GOAL} (model {ck}) ==")
    argv = ["plan", "--task", "cooking", "--goal", GOAL, "--model", str(ck), "--seed", str(seed), "--layout", "1",
            "--execute", "--record", "--out", str(plan_out)]
    if subprocess.run(gentp_command(argv)).returncode:
        raise UserError(f"the quickstart plan failed; rerun it alone with: gentp {' '.join(argv)}")
    click.echo("\n== tables so far (debug preset: tiny models, few trials) ==")
    run_chain(tables, cfg.root / "report")
    tables_md = cfg.root / "report" / "tables.md"
    click.echo(cooking_table(tables_md.read_text()) if tables_md.is_file() else "(no tables written)")
    click.echo(f"(all four tables: {tables_md})")
    rrd = plan_out / "plan.rrd"
    wall = time.perf_counter() - t0
    click.echo(f"rerun recording: {rrd}\n  open it with:  rerun {rrd}   (the viewer: pip install rerun-sdk; "
               f"on a machine without a display copy the file to one that has)")
    click.echo(f"quickstart finished in {wall:.0f} s; everything is under {cfg.root}")
    return {"root": str(cfg.root), "plan": str(plan_out / "plan.json"), "rrd": str(rrd), "wall_s": wall}
