"""The ``gentp gen-data`` and ``gentp data`` commands (thin: build a config, call one run_*).

Every field of :class:`~gentp_cli.config.PretrainDataConfig` / ``ExploreDataConfig`` is an
option whose help is the field's docstring; a given option overrides the ``--preset``.
Register on the main group with ``main.add_command(gen_data)`` and ``main.add_command(data)``;
``python -m gentp_cli.cli_data ...`` runs ``gentp`` with both registered.
"""

from __future__ import annotations

from pathlib import Path

import click

from .config import EXPLORE_PRESETS, PRESETS, PRETRAIN_PRESETS, field_docs, field_types, preset


def _show(v) -> str:
    return ",".join(map(str, v)) if isinstance(v, tuple) else str(v)


def config_options(cls: type, presets: dict, required: tuple[str, ...] = ()):
    """Decorator: one ``--field-name`` option per config field (default: the preset's value)."""
    docs, types = field_docs(cls), field_types(cls)

    def deco(f):
        for name in reversed(list(types)):
            values = {p: _show(getattr(c, name)) for p, c in presets.items()}
            shown = (f"default: {values['debug'] or '(empty)'}" if len(set(values.values())) == 1
                     else "presets: " + ", ".join(f"{p} {v or '(empty)'}" for p, v in values.items()))
            tp = types[name]
            ctype = tp if tp in (int, float, str) else str
            extra = "" if name in required else f" [{shown}]"
            f = click.option(f"--{name.replace('_', '-')}", name, type=ctype, default=None,
                             required=name in required, help=docs.get(name, "") + extra)(f)
        return f
    return deco


def run_options(kind: str):
    """The options that say how to run (none of them changes the data)."""
    def deco(f):
        opts = [
            click.option("--preset", "preset_name", type=click.Choice(PRESETS), default="debug", show_default=True,
                         help="Size preset: debug (seconds), small (hours of training on 2 CPU cores), "
                              "paper (the paper's sizes)."),
            click.option("--out", type=click.Path(path_type=Path), default=None,
                         help=f"Dataset folder (default: runs/data/{kind}-<preset>-...)."),
            click.option("--workers", default=1, show_default=True, type=int,
                         help="Worker processes, one simulator each; the bytes do not depend on it."),
            click.option("--shard", "shard", default=None, metavar="I/N",
                         help="Make only shards k with k % N == I (0-based), to split a dataset across machines; "
                              "join the parts with `gentp data merge`."),
            click.option("--resume", is_flag=True,
                         help="Continue a killed run in --out: finished shards are kept, the rest are made."),
            click.option("--preview/--no-preview", default=True, show_default=True,
                         help="Write <out>/preview.rrd (a rerun recording of a few samples) when complete."),
            *backend_options(),
        ]
        for o in reversed(opts):
            f = o(f)
        return f
    return deco


def backend_options() -> list:
    """``--backend`` and ``--ray-address`` (gen-data, eval, experiment reproduce)."""
    return [click.option("--backend", default="local", show_default=True, type=click.Choice(("local", "ray")),
                         help="Run the work units (shards, trials) as local processes or as Ray tasks "
                              "(pip install 'gentp[ray]'); results are the same either way."),
            click.option("--ray-address", default=None, metavar="auto|HOST:PORT",
                         help="Join this Ray cluster (auto: the one `ray start` runs here); "
                              "default: start a local one with --workers CPUs.")]


def with_backend_options(f):
    """Decorator adding :func:`backend_options` to a command."""
    for o in reversed(backend_options()):
        f = o(f)
    return f


def _opts(out, workers, shard, resume, preview, backend="local", ray_address=None):
    from .backend import Backend
    from .data.shards import RunOptions, parse_shard
    return RunOptions(out=out, workers=workers, shard_of=parse_shard(shard), resume=resume, preview=preview,
                      backend=Backend(backend, ray_address))


@click.group("gen-data")
def gen_data() -> None:
    """Generate datasets: static scenes for pretraining, random skill exploration for the transition model."""


@gen_data.command("pretrain")
@run_options("pretrain")
@config_options(type(PRETRAIN_PRESETS["debug"]), PRETRAIN_PRESETS)
def gen_data_pretrain(preset_name, out, workers, shard, resume, preview, backend, ray_address, **fields) -> None:
    """Scenes with random Seen instances on fixtures, in containers and stacked, random Cooked /
    Soaked states; each frame stores RGB, depth, segmentation, masks, poses and every label."""
    from .data.generate import run_gen_pretrain, with_out
    cfg = preset(PRETRAIN_PRESETS, preset_name, "gen-data pretrain").with_overrides(**fields)
    opts = with_out(_opts(out, workers, shard, resume, preview, backend, ray_address), "pretrain", f"{preset_name}-{cfg.objects}")
    run_gen_pretrain(cfg, preset_name, opts)


@gen_data.command("explore")
@run_options("explore")
@config_options(type(EXPLORE_PRESETS["debug"]), EXPLORE_PRESETS, required=("task",))
def gen_data_explore(preset_name, out, workers, shard, resume, preview, backend, ray_address, **fields) -> None:
    """Random exploration with pick, place and pour (never the same twice in a row) at a random
    pixel of a random target's true mask; failures are kept. Trajectories as traj_<i> groups."""
    from .data.generate import run_gen_explore, with_out
    cfg = preset(EXPLORE_PRESETS, preset_name, "gen-data explore").with_overrides(**fields)
    opts = with_out(_opts(out, workers, shard, resume, preview, backend, ray_address), "explore", f"{cfg.task}-{preset_name}")
    run_gen_explore(cfg, preset_name, opts)


@click.group("data")
def data() -> None:
    """Look into and combine datasets made by gen-data."""


@data.command("inspect")
@click.argument("path", type=click.Path(path_type=Path))
@click.option("--samples", default=4, show_default=True, type=int, help="Samples to write as PNG (0: none).")
@click.option("--png", type=click.Path(path_type=Path), default=None,
              help="Folder for the PNGs (default: PATH/inspect).")
@click.option("--rrd", type=click.Path(path_type=Path), default=None, help="Also write the samples to this rerun file.")
@click.option("--by-category", is_flag=True, help="Also print the balance per predicate and argument categories.")
@click.option("--goal", default=None, metavar="GOAL",
              help="Exploration data: also count the states (and trajectories) whose ground truth satisfies "
                   "each literal of GOAL and the whole GOAL, e.g. 'Inside(towel, microwave) & Soaked(towel)'; "
                   "names are those of the dataset's task (Cleaning's goals read Rearrangement data).")
@click.option("--plan", default=None, metavar="STEPS",
              help="Exploration data: also count, for each prefix of STEPS ('<skill> <name>, ...', e.g. "
                   "'pick food, place pan, pick pan, pour bowl', or 'oracle' for the task's oracle plan), how "
                   "often those steps follow one another in a trajectory, attempted and all succeeding; "
                   "with --goal also how often the whole plan ended with the goal holding.")
def data_inspect(path, samples, png, rrd, by_category, goal, plan) -> None:
    """Counts, the predicate balance table (positives / negatives per predicate), failure reasons
    of exploration data, and a few samples. Every shard's sha256 is checked first."""
    from .data.inspection import run_inspect
    run_inspect(path, samples=samples, png=png, rrd=rrd, by_category=by_category, goal=goal, plan=plan)


@data.command("merge")
@click.argument("parts", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--out", required=True, type=click.Path(path_type=Path), help="New folder for the joined dataset.")
def data_merge(parts, out) -> None:
    """Join the parts of a dataset made with --shard i/n into one dataset (shards checked, copied)."""
    from .data.merge import run_merge
    run_merge(list(parts), out)


def register(main: click.Group) -> None:
    """Add ``gen-data`` and ``data`` to the ``gentp`` group (idempotent)."""
    main.add_command(gen_data)
    main.add_command(data)


if __name__ == "__main__":   # pragma: no cover - `python -m gentp_cli.cli_data` until cli.py registers them
    from .cli import main as _main
    register(_main)
    _main(prog_name="gentp")
