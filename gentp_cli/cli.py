"""The ``gentp`` command line: a thin click layer. Each command builds a config and calls one
``run_*`` function; bad input ends in one line on stderr and exit status 2."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from .errors import UserError


class _Group(click.Group):
    """A click group that turns :class:`UserError` into one line and exit status 2."""

    def invoke(self, ctx: click.Context):
        try:
            return super().invoke(ctx)
        except UserError as e:
            click.echo(f"gentp: error: {e}", err=True)
            sys.exit(UserError.exit_code)


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(package_name="gentp")
def main() -> None:
    """gentp: learned task planning with pretrained object representations (SAPIEN/ManiSkill3).

    Pipeline: assets build -> gen-data -> train -> plan / eval -> report.
    """


# --------------------------------------------------------------------------------------- assets
@main.group(cls=_Group)
def assets() -> None:
    """Build or extend the object library (procedural meshes + CoACD convex parts)."""


@assets.command("build")
@click.option("--out", type=click.Path(path_type=Path), default=None,
              help="Library folder (default: <repo>/assets, or $GENTP_ASSETS).")
@click.option("--force", is_flag=True, help="Rebuild every mesh and decomposition, ignoring the cache.")
def assets_build(out: Path | None, force: bool) -> None:
    """Generate every object instance and fixture mesh, decompose concave ones, write the manifest.

    Cached by content: a second build only checks hashes and takes seconds."""
    from .objects.library import run_assets_build
    run_assets_build(out=out, force=force)


@assets.command("import")
@click.argument("mesh", type=click.Path(path_type=Path))
@click.option("--category", required=True, help="Object category: food, household, bowl, towel or pan.")
@click.option("--name", required=True, help="Instance name (letters, digits, '_' and '-').")
@click.option("--split", default="unseen3", show_default=True,
              help="Which object set it joins: seen, unseen1, unseen2 or unseen3.")
@click.option("--out", type=click.Path(path_type=Path), default=None, help="Library folder (default: <repo>/assets).")
def assets_import(mesh: Path, category: str, name: str, split: str, out: Path | None) -> None:
    """Import a user mesh (OBJ, GLB, STL, PLY): scaled to its category's size, decomposed, added."""
    from .objects.library import run_assets_import
    run_assets_import(mesh=mesh, category=category, name=name, split=split, out=out)


def run() -> None:
    """Console entry point: click usage errors also end in one line and exit status 2."""
    try:
        main(standalone_mode=False)
    except click.exceptions.Abort:
        click.echo("gentp: aborted", err=True)
        sys.exit(130)
    except click.exceptions.UsageError as e:
        hint = f" (see '{e.ctx.command_path} --help')" if e.ctx is not None else ""
        click.echo(f"gentp: error: {e.format_message()}{hint}", err=True)
        sys.exit(2)
    except click.exceptions.ClickException as e:
        click.echo(f"gentp: error: {e.format_message()}", err=True)
        sys.exit(e.exit_code)
    except UserError as e:
        click.echo(f"gentp: error: {e}", err=True)
        sys.exit(UserError.exit_code)


# ---------------------------------------------------------------------------------------- bench
@main.group(cls=_Group)
def bench() -> None:
    """Measurements of the low level: the oracle plan, rendering and skill throughput."""


@bench.command("oracle")
@click.option("--task", required=True, help="Task spec name (a file in tasks/, e.g. cooking).")
@click.option("--layout", default=None,
              help="Layout name or 1-based number (default: the only layout; a task with several draws one per episode).")
@click.option("--objects", default="seen", show_default=True,
              help="Object set (seen, unseen1, unseen2, unseen3) or comma-separated instance names.")
@click.option("--episodes", default=20, show_default=True, type=int, help="Number of seeded episodes.")
@click.option("--seed", default=0, show_default=True, type=int, help="Seed of the first episode (then +1 each).")
@click.option("--record", is_flag=True, help="Write a rerun recording (RGB, depth, segmentation, targets, predicates).")
@click.option("--out", type=click.Path(path_type=Path), default=None, help="Output folder (default: runs/oracle/<tag>).")
@click.option("--held-tilt", default=0.0, show_default=True, type=float,
              help="Radians the hand turns at the home pose to show a held object that hides under it "
                   "(0: always pointing down; see gen-data --held-tilt).")
def bench_oracle(task, layout, objects, episodes, seed, record, out, held_tilt) -> None:
    """Execute the task's ground-truth plan with pixels from the true masks; the last line is
    `oracle success: K/N`."""
    from .sim.oracle_bench import run_bench_oracle
    objs = objects if "," not in objects else [s.strip() for s in objects.split(",") if s.strip()]
    run_bench_oracle(task, layout, objs, episodes, seed, record, out, held_tilt)


# ------------------------------------------------------------------------------------------ sim
@main.group(cls=_Group)
def sim() -> None:
    """Poke the simulated kitchen directly: one skill at one pixel."""


@sim.command("skill")
@click.option("--task", required=True, help="Task spec name (a file in tasks/).")
@click.option("--skill", "skill_name", required=True, type=click.Choice(["pick", "place", "pour"]),
              help="Which skill to run.")
@click.option("--pixel", required=True, help="ROW,COL of the 128x128 observation (0-based).")
@click.option("--then", "then", multiple=True,
              help="Further SKILL:ROW,COL steps, each on the observation after the previous one.")
@click.option("--layout", default=None, help="Layout name or 1-based number.")
@click.option("--objects", default="seen", show_default=True, help="Object set or comma-separated instance names.")
@click.option("--seed", default=0, show_default=True, type=int, help="Episode seed.")
@click.option("--save", type=click.Path(path_type=Path), default=None,
              help="Write the observation before each skill and the final one as PNGs into this folder.")
@click.option("--held-tilt", default=0.0, show_default=True, type=float,
              help="Radians the hand turns at the home pose to show a held object that hides under it "
                   "(0: always pointing down; see gen-data --held-tilt).")
def sim_skill(task, skill_name, pixel, then, layout, objects, seed, save, held_tilt) -> None:
    """Reset a seeded episode and execute SKILL at PIXEL (then the --then steps); prints each
    result (success or failure reason, 3D point, target) and the true predicates after."""
    from .sim.poke import run_sim_skill
    objs = objects if "," not in objects else [s.strip() for s in objects.split(",") if s.strip()]
    run_sim_skill(task, [(skill_name, pixel)] + [tuple(t.split(":", 1)) if ":" in t else (t, "") for t in then],
                  layout, objs, seed, save, held_tilt)


# ------------------------------------------------------------------------- gen-data and data
from .cli_data import register as _register_data  # noqa: E402  (the data commands live in their own file)

_register_data(main)
from .cli_train import register as _register_train  # noqa: E402

_register_train(main)
from .cli_plan import register as _register_plan  # noqa: E402

_register_plan(main)
from .cli_report import register as _register_report  # noqa: E402

_register_report(main)
from .cli_experiment import register as _register_experiment  # noqa: E402

_register_experiment(main)
