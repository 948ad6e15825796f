"""The ``gentp plan`` and ``gentp eval`` commands (thin: build a config, call one run_*).

Register on the main group with :func:`register`; ``python -m gentp_cli.cli_plan ...`` runs
``gentp`` with them registered.
"""

from __future__ import annotations

from pathlib import Path

import click

from .cli_data import with_backend_options
from .plan.sampler_config import SamplerConfig

_S = SamplerConfig.__dataclass_fields__


def _doc(cls, name: str) -> str:
    import ast
    import inspect
    src = inspect.getsource(cls)
    body = ast.parse(src).body[0].body
    for a, b in zip(body, body[1:]):
        if isinstance(a, ast.AnnAssign) and a.target.id == name and isinstance(b, ast.Expr):
            return str(b.value.value)
    return ""


def _search_options(f):
    for o in reversed([
        click.option("--max-pixels", type=int, default=SamplerConfig.max_pixels, show_default=True,
                     help=_doc(SamplerConfig, "max_pixels")),
        click.option("--threshold", type=float, default=SamplerConfig.threshold, show_default=True,
                     help=_doc(SamplerConfig, "threshold")),
        click.option("--pixelwise", is_flag=True,
                     help="The unpruned variant of the appendix: every masked pixel is a node (no stride, no grouping)."),
        click.option("--no-merge", is_flag=True,
                     help="Expand nodes whose predicted symbolic state was already reached (the paper's plain BFS)."),
        click.option("--no-narrow", is_flag=True,
                     help="Evaluate every (skill, target) at every level, as the paper does. By default a pair is "
                          "skipped when none of its candidates could reach the goal in the steps left: it copies "
                          "(frame axioms, effects) a goal atom that is false at its node and that too few later "
                          "targets could change. The same goal plans and partial plans, fewer model calls."),
        click.option("--time-limit", type=float, default=1000.0, show_default=True,
                     help="Seconds after which the search stops and reports that the limit was hit."),
        click.option("--beam", type=int, default=0, show_default=True,
                     help="Keep only N nodes of each search level: those satisfying most of the goal's literals, "
                          "then the most confident (0: all, the paper's breadth-first search); faster, but "
                          "a plan through a pruned node is not found."),
        click.option("--pixel-choice", type=click.Choice(["region", "central", "confidence"]), default="region",
                     show_default=True,
                     help="Which pixel stands for a predicted state: region: of the pixels predicting it, "
                          "the one nearest the middle of those on the surface patch (pixels linked in 3D "
                          "through the depth) of the most confident one, so that a state predicted on two "
                          "surfaces, such as a microwave's roof and its floor, is not placed on the edge between "
                          "them; central: the one nearest the middle of all of them; confidence: the most "
                          "confident (the paper), often at a container's far rim or a stove's edge."),
        click.option("--predicted-masks", is_flag=True,
                     help="Ours: take every candidate pixel from the predicted masks f_seg, as in the paper (by "
                          "default the observed segmentation gives them where it still holds: every object in "
                          "the frame planned from, fixtures at every depth; never for a model without f_seg, as Ours "
                          "w.o. seg, whose candidates are the whole map)."),
        click.option("--no-static-fixtures", is_flag=True,
                     help="Let the model change atoms between two fixtures, e.g. OnTop(sink, counter). By "
                          "default they keep their observed values: no skill moves a fixture, and a predicted "
                          "change there is noise that splits one state into several search nodes."),
        click.option("--no-invariants", is_flag=True,
                     help="Decode every predicted atom on its own, as the paper does. By default a predicted "
                          "state is decoded as the most likely one a real scene can be in (one object held, a "
                          "held object resting on nothing, no two objects on each other, at most two supports "
                          "and one fixture under an object)."),
        click.option("--no-preconditions", is_flag=True,
                     help="Evaluate every skill on every target in every node. By default a (skill, target) "
                          "is skipped when the model's exploration data says it never succeeds with the "
                          "node's predicted hand (e.g. a pick while holding something)."),
        click.option("--effects", is_flag=True,
                     help="Keep, in every predicted state, the parent's value of each atom that at most 1% of "
                          "the steps of the model's exploration data with that (skill, target) changed (e.g. "
                          "no Cooked(food) after a place in the bowl when places on the pan cooked it). "
                          "Off by default."),
        click.option("--no-frame", is_flag=True,
                     help="Decode the atoms of names a skill does not touch as the model predicts them (the "
                          "paper). By default an atom none of whose names is the skill's target or held keeps "
                          "its parent's value where the model's exploration data says the skill leaves such "
                          "atoms alone (e.g. B stays in the sink while A is placed on the stove)."),
        click.option("--target-frame", is_flag=True,
                     help="Also keep the skill's target's own unary atoms (Cooked, Soaked, ...) at the parent's "
                          "value where the model's exploration data says the skill never changes them on its "
                          "target (at most 1% of steps), e.g. picking the cooked food leaves it cooked; off "
                          "by default, and off with --no-frame."),
        click.option("--target-pairs", is_flag=True,
                     help="Also keep, at the parent's value, the relations (OnTop, Inside) between the skill's "
                          "target and a name neither held nor resting on or in a held name, where the model's "
                          "exploration data says the skill changes at most 1% of them (per predicate, side and "
                          "value), e.g. placing in the microwave while holding A leaves the towel in the sink; "
                          "off by default, and off with --no-frame."),
        click.option("--held-pairs", is_flag=True,
                     help="Also keep, at the parent's value, the relations between a held name and a name apart "
                          "from the skill's target (not it, not what it rests on or in, not carried), where the "
                          "model's exploration data says the skill changes at most 1% of them (per predicate, "
                          "side and value), e.g. placing A on B in the sink does not put A on the stove; off by "
                          "default, and off with --no-frame."),
        click.option("--occlusion", is_flag=True, help=_doc(SamplerConfig, "occlusion")),
        click.option("--hand-state", is_flag=True,
                     help="At the search's root, take InHand from the robot's grasp state: with nothing in the "
                          "gripper no object is held, whatever the model reads off the image (the decoded "
                          "InHand atoms stay while it holds something). Beyond the paper; off by default."),
        click.option("--hand-full", is_flag=True,
                     help="At the search's root, while the gripper holds something and the model reads nothing "
                          "held (the object hides under the hand), read the object it finds most likely held "
                          "as held, so that no pick is planned with a full hand. Beyond the paper; off by "
                          "default."),
        click.option("--no-goal-central", is_flag=True,
                     help="Keep one goal-satisfying candidate per predicted state, as for any other state. By "
                          "default a (skill, target)'s goal-satisfying candidates are one, at the pixel nearest "
                          "the middle of them all: atoms beyond the goal (e.g. Cooked(A) predicted at a stove's "
                          "rim) only split them into regions whose middle can lie at an edge."),
    ]):
        f = o(f)
    return f


def _sampler(max_pixels, threshold, pixelwise, pixel_choice, predicted_masks, no_static_fixtures,
             no_invariants, no_preconditions, effects, no_frame, occlusion=False,
             no_goal_central=False, target_frame=False, target_pairs=False, held_pairs=False,
             hand_state=False, hand_full=False) -> SamplerConfig:
    return SamplerConfig(max_pixels=max_pixels, threshold=threshold, pixelwise=pixelwise, pixel_choice=pixel_choice,
                         observed_masks=not predicted_masks, static_fixtures=not no_static_fixtures,
                         invariants=not no_invariants, preconditions=not no_preconditions, effects=effects,
                         frame=not no_frame, occlusion=occlusion, goal_central=not no_goal_central,
                         target_frame=target_frame and not no_frame, target_pairs=target_pairs and not no_frame,
                         held_pairs=held_pairs and not no_frame, hand_state=hand_state,
                         hand_full=hand_full)


_reground_option = click.option(
    "--reground", is_flag=True,
    help="Before each later step of a plan whose pixel no longer lies on its target in the real observation, "
         "choose its pixel again there (Alg. 1 at that frame for the planned skill and target, the candidate "
         "predicting the planned state most closely); the plan's skills and targets stay. Off by default.")

_retries_option = click.option(
    "--retries", type=click.IntRange(min=0), default=0, show_default=True,
    help="After a skill the simulator reports failed (nothing grasped, blocked, ...), search again at once "
         "from the real observation, leaving out for that skill and target the map cell of the pixel that "
         "failed (pixels within 3); at most this many times per episode, each adding one step to the step budget "
         "(beyond the paper; 0: a failed step is followed by the rest of the plan).")


@click.command("plan")
@click.option("--task", required=True, help="Task spec (rearrangement, cleaning, cooking).")
@click.option("--goal", required=True, help="Conjunction of predicates, e.g. 'Cooked(food) & OnTop(food, bowl)'.")
@click.option("--model", type=click.Path(path_type=Path), required=True, help="Transition checkpoint folder.")
@click.option("--objects", default="seen", show_default=True,
              help="Object set: seen, unseen1, unseen2, unseen3, or explored (the instances of the model's "
                   "exploration data, in their roles there).")
@click.option("--layout", default=None, help="Layout name or 1-based number.")
@click.option("--seed", type=int, default=0, show_default=True, help="Episode seed.")
@click.option("--max-depth", type=int, default=None, help="Most skills in the plan (default: the task's).")
@click.option("--execute", is_flag=True, help="Run the plan in the simulator; success from the true predicates.")
@click.option("--replan", is_flag=True,
              help="Execute (implies --execute), re-encoding and searching again after every skill.")
@click.option("--partial", is_flag=True,
              help="Execute (implies --execute) and, when no plan reaches the goal, execute the plan that "
                   "satisfies most of its literals (then the shortest, the most confident), then search again "
                   "from the real observation once it is done, within the task's step budget.")
@_reground_option
@_retries_option
@click.option("--record", is_flag=True, help="Write plan.rrd (search tree, effect/confidence maps, episode).")
@click.option("--out", type=click.Path(path_type=Path), default=None, help="Output folder (default: runs/plan/...).")
@_search_options
def plan(task, goal, model, objects, layout, seed, max_depth, execute, replan, partial, reground, retries, record, out,
         max_pixels, threshold, pixelwise, no_merge, no_narrow, time_limit, beam, pixel_choice, predicted_masks,
         no_static_fixtures, no_invariants, no_preconditions, effects, no_frame, target_frame, target_pairs,
         held_pairs, occlusion, hand_state, hand_full, no_goal_central) -> None:
    """Search a plan for GOAL with a learned transition model (Alg. 1 + 2), print it as a table,
    write plan.json; --execute runs it in the simulator."""
    from .sim.spec import check_goal
    check_goal(task, goal)                                  # before torch and the simulator are loaded
    from .plan.run import PlanConfig, run_plan
    run_plan(PlanConfig(task, goal, model, objects, layout, seed, max_depth,
                        execute or replan or partial or reground or retries > 0,
                        replan,
                        record, out, _sampler(max_pixels, threshold, pixelwise, pixel_choice, predicted_masks,
                                              no_static_fixtures, no_invariants, no_preconditions, effects, no_frame,
                                              occlusion, no_goal_central, target_frame, target_pairs, held_pairs,
                                              hand_state, hand_full),
                        not no_merge, time_limit, beam, partial, not no_narrow, reground, retries))


@click.group("eval", invoke_without_command=True)
@click.option("--task", default=None, help="Task spec (rearrangement, cleaning, cooking).")
@click.option("--model", "models", multiple=True, type=click.Path(path_type=Path),
              help="Transition checkpoint (repeat: one per method and training seed).")
@click.option("--objects", default="seen", show_default=True,
              help="Comma-separated object sets: seen, unseen1, unseen2, unseen3, explored (the instances of "
                   "each model's exploration data, in their roles there).")
@click.option("--trials", type=int, default=30, show_default=True, help="Episodes per (model, object set).")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the first episode.")
@click.option("--out", type=click.Path(path_type=Path), default=None, help="Results folder (resumable).")
@click.option("--workers", type=int, default=1, show_default=True, help="Worker processes (spawned).")
@click.option("--replan", is_flag=True, help="Closed loop: replan after every executed skill.")
@click.option("--partial", is_flag=True,
              help="When no plan reaches the goal, execute the plan that satisfies most of its literals and "
                   "search again from the real observation once it is done (within the step budget).")
@_reground_option
@_retries_option
@with_backend_options
@_search_options
@click.pass_context
def eval_(ctx, task, models, objects, trials, seed, out, workers, replan, partial, reground, retries, backend,
          ray_address,
          max_pixels, threshold, pixelwise, no_merge, no_narrow, time_limit, beam, pixel_choice, predicted_masks,
         no_static_fixtures, no_invariants, no_preconditions, effects, no_frame, target_frame, target_pairs,
         held_pairs, occlusion, hand_state, hand_full, no_goal_central) -> None:
    """Success of methods x seeds x trials x object sets on a task's goal; per-trial JSON lines
    (success, plan, planning time, nodes, model evaluations) and summary.json in --out."""
    if ctx.invoked_subcommand is not None:
        return
    from .errors import UserError
    from .sim.spec import load_spec
    if task is None or not models:
        raise UserError("gentp eval needs --task and at least one --model (or the subcommand search-time)")
    load_spec(task)                                         # an unknown task fails before torch is loaded
    from .backend import Backend
    from .plan.evaluate import EvalConfig, run_eval
    run_eval(EvalConfig(task, tuple(models), tuple(s.strip() for s in objects.split(",") if s.strip()), trials,
                        seed, out, workers, replan, _sampler(max_pixels, threshold, pixelwise, pixel_choice, predicted_masks, no_static_fixtures,
                                 no_invariants, no_preconditions, effects, no_frame, occlusion,
                                 no_goal_central, target_frame, target_pairs, held_pairs, hand_state, hand_full),
                        not no_merge, time_limit, Backend(backend, ray_address), beam, partial, not no_narrow,
                        reground, retries))


@eval_.command("search-time")
@click.option("--model", type=click.Path(path_type=Path), required=True, help="Rearrangement transition checkpoint.")
@click.option("--rollouts", type=int, default=20, show_default=True, help="Episodes per plan length.")
@click.option("--steps", default="1,2,3,4,5", show_default=True, help="Plan lengths to time.")
@click.option("--time-limit", type=float, default=1000.0, show_default=True, help="Seconds per search.")
@click.option("--variants", default="pruned,bounded,planned,pixelwise", show_default=True,
              help="Comma-separated: pruned (Alg. 1 in the paper's BFS), merged (pruned + merge), bounded "
                   "(merged + branch and bound + every level narrowed to the goal in the steps left: gentp plan's "
                   "search), narrowed (bounded, the last level narrowed only), unnarrowed (bounded, no level "
                   "narrowed), planned (bounded + --effects --target-pairs --held-pairs, as the debug and small presets "
                   "evaluate), pixelwise, beam (bounded + --beam).")
@click.option("--beam", type=int, default=8, show_default=True, help="Nodes kept per level by the beam variant.")
@click.option("--out", type=click.Path(path_type=Path), default=None, help="Where search_time.json goes.")
def search_time(model, rollouts, steps, time_limit, variants, beam, out) -> None:
    """The appendix protocol: Rearrangement goals needing 1..5 steps, pruned vs pixel-wise, mean and 95% CI."""
    from .plan.search_time import SearchTimeConfig, run_search_time
    run_search_time(SearchTimeConfig(model, rollouts, tuple(int(s) for s in steps.split(",")), time_limit,
                                     tuple(v.strip() for v in variants.split(",")), out, beam))


def register(main: click.Group) -> None:
    """Add ``plan`` and ``eval`` to the ``gentp`` group (idempotent)."""
    main.add_command(plan)
    main.add_command(eval_, "eval")


if __name__ == "__main__":   # pragma: no cover - until cli.py registers it
    from .cli import main as _main
    from .cli import run as _run
    register(_main)
    _run()
