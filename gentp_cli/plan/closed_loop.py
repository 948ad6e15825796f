"""Open-loop execution of a plan, ``--replan``: re-encode the real observation after every
executed skill and search again from it (closed loop), and ``--partial``: when no plan reaches
the goal, execute the search's best partial plan (:attr:`~.search.SearchResult.partial`) and
search again from the real observation once it is done, and ``--reground``: a later step whose
pixel no longer lies on its target gets one chosen on the real observation (plan/reground.py),
and ``--retries K``: after a skill the simulator reports failed (nothing grasped, blocked, ...)
search again from the real observation at once, leaving out for that skill and target the pixels
near the one that failed, up to K times a trial (beyond the paper). All within the task's step
budget, which each retry extends by the step that failed."""

from __future__ import annotations

from dataclasses import replace
from typing import Any, Sequence

from ..sim import skills
from ..symbols import Goal
from .execute import execute_steps, goal_holds
from .hand import grasp_state
from .planner import SearchConfig, plan_from_frame, step_rows
from .reground import reground_pixel
from .search import SearchResult

#: Pixels of the 128 frame around a failed step's pixel that a retry's search leaves out for that
#: skill and target: its own cell of a 32-cell skill-effect map (4 pixels wide) and no other -- an
#: object of the kitchen is 2 to 4 cells across (B: its 8 cells touching it all lie within 6 pixels
#: of its middle).
AVOID_RADIUS_PX = 3.0


def rows_to_execute(res: SearchResult, names: Sequence[str], frame, param_kind: str, partial: bool) -> list[dict]:
    """The plan's rows, or with ``partial`` and no plan found, the best partial plan's (maybe none)."""
    if res.found or not partial:
        return step_rows(res, names, frame, param_kind)
    return step_rows(replace(res, plan=res.partial), names, frame, param_kind)


def execute_or_replan(env, lm, names: Sequence[str], goal: Goal, rows: list[dict], cfg, search: SearchConfig,
                      episode: list, n_roles: int | None = None) -> dict[str, Any]:
    """Execute ``rows`` (open loop) or, with ``cfg.replan``, search again after each step, or with
    ``cfg.partial``, search again when the rows run out before the goal holds; with
    ``cfg.reground`` a step after the first of a plan whose pixel misses its target in the frame
    it is executed in gets a pixel chosen there (:func:`~.reground.reground_pixel`; the step records
    the ``planned_pixel`` it replaced); with ``cfg.retries`` K, a failed step is followed at once by a
    search from the real observation that avoids its (skill, target, pixel), K times at most, each
    adding a step to the budget. ``episode`` receives (rgb (H,W,3), SkillResult) per executed step
    for the recording."""
    partial, reground = bool(getattr(cfg, "partial", False)), bool(getattr(cfg, "reground", False))
    retries = int(getattr(cfg, "retries", 0) or 0)
    if not cfg.replan and not partial and not reground and not retries:
        return execute_steps(env, rows, goal, lambda i, f, r: episode.append((f.rgb, r)))
    steps, replans, regrounded, queue = [], 0, 0, list(rows)
    failed: list[tuple[str, str, list[int]]] = []  # (skill, planned target, pixel) of each retried failure
    fresh, retry = True, False                     # the queue's next row was planned on this frame
    while len(steps) < search.max_depth + len(failed) and not goal_holds(env, goal):
        frame = env.observe()
        if steps and (cfg.replan or (partial and not queue) or retry):
            left = search.max_depth + len(failed) - len(steps)
            res, _ = plan_from_frame(lm, frame, names, goal, cfg.sampler, replace(search, max_depth=left), cfg.seed,
                                     n_roles=n_roles, avoid=failed, avoid_radius=AVOID_RADIUS_PX,
                                     holding=grasp_state(env))
            replans += 1
            queue, fresh = rows_to_execute(res, names, frame, lm.model.param_kind, partial), True
        if not queue:
            break
        row, pixel = queue.pop(0), None
        if reground and not fresh:
            pixel = reground_pixel(lm, frame, names, row, cfg.sampler, cfg.seed, n_roles,
                                   avoid=failed, avoid_radius=AVOID_RADIUS_PX)
        fresh = False
        moved = pixel is not None and list(pixel) != list(row["pixel"])
        regrounded += int(moved)
        r = skills.execute(env, frame, row["skill"], tuple(pixel if moved else row["pixel"]))
        episode.append((frame.rgb, r))
        steps.append({"step": len(steps) + 1, "skill": row["skill"], "planned_target": row["target"],
                      "pixel": list(r.pixel), "hit": r.target, "success": bool(r.success), "reason": r.reason,
                      **({"planned_pixel": list(row["pixel"])} if moved else {})})
        retry = not r.success and len(failed) < retries
        if retry:
            failed.append((row["skill"], row["target"], [int(v) for v in r.pixel]))
            queue = []
    out = execute_steps(env, [], goal)
    out.update({"steps": steps, "replans": replans, "regrounded": regrounded, "retried": len(failed)})
    return out
