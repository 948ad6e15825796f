"""Open-loop execution of a plan, ``--replan``: re-encode the real observation after every
executed skill and search again from it (closed loop), and ``--partial``: when no plan reaches
the goal, execute the search's best partial plan (:attr:`~.search.SearchResult.partial`) and
search again from the real observation once it is done, and ``--reground``: a later step whose
pixel no longer lies on its target gets one chosen on the real observation (plan/reground.py).
All within the task's step budget."""

from __future__ import annotations

from dataclasses import replace
from typing import Any, Sequence

from ..sim import skills
from ..symbols import Goal
from .execute import execute_steps, goal_holds
from .planner import SearchConfig, plan_from_frame, step_rows
from .reground import reground_pixel
from .search import SearchResult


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
    the ``planned_pixel`` it replaced). ``episode`` receives (rgb (H,W,3), SkillResult) per executed step for the recording."""
    partial, reground = bool(getattr(cfg, "partial", False)), bool(getattr(cfg, "reground", False))
    if not cfg.replan and not partial and not reground:
        return execute_steps(env, rows, goal, lambda i, f, r: episode.append((f.rgb, r)))
    steps, replans, regrounded, queue = [], 0, 0, list(rows)
    fresh = True                                   # the queue's next row was planned on this frame
    while len(steps) < search.max_depth and not goal_holds(env, goal):
        frame = env.observe()
        if steps and (cfg.replan or (partial and not queue)):
            res, _ = plan_from_frame(lm, frame, names, goal, cfg.sampler,
                                     replace(search, max_depth=search.max_depth - len(steps)), cfg.seed,
                                     n_roles=n_roles)
            replans += 1
            queue, fresh = rows_to_execute(res, names, frame, lm.model.param_kind, partial), True
        if not queue:
            break
        row, pixel = queue.pop(0), None
        if reground and not fresh:
            pixel = reground_pixel(lm, frame, names, row, cfg.sampler, cfg.seed, n_roles)
        fresh = False
        moved = pixel is not None and list(pixel) != list(row["pixel"])
        regrounded += int(moved)
        r = skills.execute(env, frame, row["skill"], tuple(pixel if moved else row["pixel"]))
        episode.append((frame.rgb, r))
        steps.append({"step": len(steps) + 1, "skill": row["skill"], "planned_target": row["target"],
                      "pixel": list(r.pixel), "hit": r.target, "success": bool(r.success), "reason": r.reason,
                      **({"planned_pixel": list(row["pixel"])} if moved else {})})
    out = execute_steps(env, [], goal)
    out.update({"steps": steps, "replans": replans, "regrounded": regrounded})
    return out
