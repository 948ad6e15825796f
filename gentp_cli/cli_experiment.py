"""The ``gentp experiment`` and ``gentp quickstart`` commands (thin: build a config, call one run_*)."""

from __future__ import annotations

from pathlib import Path

import click

from .cli_data import with_backend_options
from .config import check_held_tilt
from .paths import runs_dir

PRESET_HELP = "debug (minutes, for checks), small (this 2-core machine), paper (a GPU machine)."


def _ints(text: str | None, option: str = "--seeds", example: str = "0,1,2") -> tuple[int, ...] | None:
    from .errors import UserError
    if text is None:
        return None
    try:
        return tuple(int(s) for s in text.split(",") if s.strip())
    except ValueError:
        raise UserError(f"{option} must be comma-separated integers, e.g. {example} (got '{text}')") from None


def _sizes(text: str | None) -> tuple[int, ...]:
    """``--fig6``: positive trajectory counts per layout (empty: none)."""
    from .errors import UserError
    sizes = _ints(text, "--fig6", "100,200") or ()
    if any(n < 1 for n in sizes):
        raise UserError(f"--fig6 sizes must be positive trajectory counts per layout, e.g. 100,200 (got '{text}')")
    return tuple(sorted(set(sizes)))


def _names(text: str | None) -> tuple[str, ...] | None:
    return None if text is None else tuple(s.strip() for s in text.split(",") if s.strip())


@click.group("experiment")
def experiment() -> None:
    """Whole-paper experiments as resumable chains of gentp commands."""


@experiment.command("reproduce")
@click.option("--preset", type=click.Choice(("debug", "small", "paper")), default="small", show_default=True,
              help=PRESET_HELP)
@click.option("--root", type=click.Path(path_type=Path), default=None,
              help="Folder of the whole experiment (default: runs/reproduce-<preset>).")
@click.option("--tasks", default=None, help="Comma-separated tasks (default: rearrangement,cleaning,cooking).")
@click.option("--methods", default=None, help="Comma-separated methods (default: all five).")
@click.option("--seeds", default=None, help="Comma-separated training seeds (default: small 0; paper 0,1,2).")
@click.option("--objects", default=None, help="Comma-separated object sets to evaluate (default: seen,unseen1-3).")
@click.option("--trials", type=int, default=None, help="Eval episodes per model and object set "
              "(default: debug 2, small 10, paper 30).")
@click.option("--workers", type=int, default=1, show_default=True, help="Worker processes for data and eval.")
@click.option("--plan-time-limit", type=float, default=None,
              help="Seconds per search in eval; a trial that hits it fails (default: debug/small 60, paper 1000).")
@click.option("--search-rollouts", type=int, default=None,
              help="Episodes per plan length of the search-time protocol (default: debug 2, small 10, paper 20).")
@click.option("--search-time-limit", type=float, default=None,
              help="Seconds per search in the search-time protocol (default: debug 60, small 120, paper 1000).")
@click.option("--partial/--no-partial", default=None,
              help="Eval with --partial: execute the best partial plan when no plan reaches the goal, then search "
                   "again (beyond the paper; default: on for debug/small, off for paper).")
@click.option("--reground/--no-reground", default=None,
              help="Eval with --reground: a later plan step whose pixel no longer lies on its target gets one "
                   "chosen on the real observation (beyond the paper; default: on for debug/small, off for paper).")
@click.option("--effects/--no-effects", default=None,
              help="Eval with --effects: an atom a (skill, target) changed in at most 1% of its exploration "
                   "steps keeps the parent's value (beyond the paper; default: on for debug/small, off for paper).")
@click.option("--target-pairs/--no-target-pairs", default=None,
              help="Eval with --target-pairs: a skill's relations between its target and a name it does not "
                   "carry keep the parent's value where the data says they rarely change (beyond the paper; "
                   "default: on for debug/small, off for paper).")
@click.option("--held-pairs/--no-held-pairs", default=None,
              help="Eval with --held-pairs: a skill's relations between a held name and a name apart from its "
                   "target (not it, not what it rests on or in) keep the parent's value where the data says they "
                   "rarely change (beyond the paper; default: on for debug/small, off for paper).")
@click.option("--hand-state/--no-hand-state", default=None,
              help="Eval with --hand-state: at the search's root no object is held while the gripper holds "
                   "nothing, whatever the model reads off the image (beyond the paper; default: on for "
                   "debug/small, off for paper).")
@click.option("--hand-full/--no-hand-full", default=None,
              help="Eval with --hand-full: at the search's root, while the gripper holds something the model "
                   "reads as nothing held, the object it finds most likely held is held (beyond the paper; "
                   "default: on for debug/small, off for paper).")
@click.option("--retries", type=click.IntRange(min=0), default=None,
              help="Eval with --retries N: after a skill the simulator reports failed, search again at once "
                   "avoiding its pixel, N times a trial at most (beyond the paper; default: 1 for debug/small, "
                   "0 for paper).")
@click.option("--observed-masks/--predicted-masks", default=None,
              help="Eval with Ours' candidate pixels from the observed segmentation where it still holds, or "
                   "with --predicted-masks from f_seg everywhere (the paper); Ours w.o. seg gets the whole map "
                   "either way (beyond the paper; default: observed for debug/small, predicted for paper).")
@click.option("--held-tilt", type=float, default=0.0, show_default=True,
              help="gen-data --held-tilt of every dataset: radians the hand turns at the home pose to show a "
                   "held object that would hide under it (0: pointing down, as before).")
@click.option("--fig6", "fig6", default=None,
              help="Comma-separated training-data sizes for Fig. 6, trajectories per Cooking layout (e.g. "
                   "100,200): every method x seed is also trained on that many per layout and evaluated on "
                   "Cooking, Seen (default: none; the full-data models are the figure's 'all' point).")
@with_backend_options
@click.option("--no-search-time", is_flag=True, help="Skip the search-time protocol (Table IV).")
@click.option("--dry-run", is_flag=True, help="List the steps and which are done; run nothing.")
def reproduce(preset, root, tasks, methods, seeds, objects, trials, workers, plan_time_limit, search_rollouts,
              search_time_limit, partial, reground, effects, target_pairs, held_pairs, hand_state, hand_full, retries,
              observed_masks,
              held_tilt,
              fig6,
              backend, ray_address, no_search_time, dry_run) -> None:
    """Assets, datasets, pretraining, every method x seed, eval, search time and the report, in order.

    Rerunning skips the steps whose outputs' manifests say they are finished (and match this
    preset); a killed step resumes. Ends by printing where the tables are."""
    from .experiment.chain import EXPERIMENT_PRESETS, PRESET_FIELDS, ExperimentConfig, plan_chain, run_chain
    d = EXPERIMENT_PRESETS[preset]
    kw = {k: v for k, v in (("tasks", _names(tasks)), ("methods", _names(methods)), ("seeds", _ints(seeds)),
                            ("objects", _names(objects)), ("trials", trials), ("plan_time_limit", plan_time_limit),
                            ("search_rollouts", search_rollouts),
                            ("search_time_limit", search_time_limit), ("partial", partial),
                            ("reground", reground), ("effects", effects), ("target_pairs", target_pairs),
                            ("held_pairs", held_pairs), ("hand_state", hand_state),
                            ("hand_full", hand_full),
                            ("retries", retries), ("observed_masks", observed_masks)) if v is not None}
    check_held_tilt(held_tilt)
    cfg = ExperimentConfig(preset, Path(root or runs_dir() / f"reproduce-{preset}"), workers=workers,
                           search_time=not no_search_time, backend=backend, ray_address=ray_address,
                           held_tilt=held_tilt, fig6=_sizes(fig6), **{**{k: d[k] for k in PRESET_FIELDS}, **kw})
    run_chain(plan_chain(cfg), cfg.root, dry_run)
    if not dry_run:
        click.echo(f"results: {cfg.root}/eval, tables: {cfg.root}/report/tables.md, figures: "
                   f"{cfg.root}/report/figures, log: {cfg.root}/chain.json")


@click.command("quickstart")
@click.option("--root", type=click.Path(path_type=Path), default=None,
              help="Folder of the quickstart run (default: runs/quickstart).")
@click.option("--workers", type=int, default=1, show_default=True, help="Worker processes for data and eval.")
@click.option("--seed", type=int, default=0, show_default=True, help="Episode seed of the demonstrated plan.")
def quickstart(root, workers, seed) -> None:
    """The whole pipeline on the debug preset for Cooking (a few minutes on 2 cores): data,
    pretraining, the transition model, eval, then a plan for 'Cooked(food) & OnTop(food, bowl)'
    executed in the simulator, the tables so far, and the rerun recording's path."""
    from .experiment.quickstart import run_quickstart
    run_quickstart(root, workers, seed)


def register(main: click.Group) -> None:
    """Add ``experiment`` and ``quickstart`` to the ``gentp`` group."""
    main.add_command(experiment)
    main.add_command(quickstart)
