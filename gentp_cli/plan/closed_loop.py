"""Open-loop execution of a plan, ``--replan``: re-encode the real observation after every
executed skill and search again from it (closed loop), and ``--partial``: when no plan reaches
the goal, execute the search's best partial plan (:attr:`~.search.SearchResult.partial`) and
search again from the real observation once it is done. All within the task's step budget."""

from __future__ import annotations

from dataclasses import replace
from typing import Any, Sequence

from ..sim import skills
from ..symbols import Goal
from .execute import execute_steps, goal_holds
from .planner import SearchConfig, plan_from_frame, step_rows
from .search import SearchResult


def rows_to_execute(res: SearchResult, names: Sequence[str], frame, param_kind: str, partial: bool) -> list[dict]:
    """The plan's rows, or with ``partial`` and no plan found, the best partial plan's (maybe none)."""
    if res.found or not partial:
        return step_rows(res, names, frame, param_kind)
    return step_rows(replace(res, plan=res.partial), names, frame, param_kind)


def execute_or_replan(env, lm, names: Sequence[str], goal: Goal, rows: list[dict], cfg, search: SearchConfig,
                      episode: list, n_roles: int | None = None) -> dict[str, Any]:
    """Execute ``rows`` (open loop) or, with ``cfg.replan``, search again after each step, or with
    ``cfg.partial``, search again when the rows run out before the goal holds; ``episode``
    receives (rgb (H,W,3), SkillResult) per executed step for the recording."""
    partial = bool(getattr(cfg, "partial", False))
    if not cfg.replan and not partial:
        return execute_steps(env, rows, goal, lambda i, f, r: episode.append((f.rgb, r)))
    steps, replans, queue = [], 0, list(rows)
    while len(steps) < search.max_depth and not goal_holds(env, goal):
        frame = env.observe()
        if steps and (cfg.replan or not queue):
            res, _ = plan_from_frame(lm, frame, names, goal, cfg.sampler,
                                     replace(search, max_depth=search.max_depth - len(steps)), cfg.seed,
                                     n_roles=n_roles)
            replans += 1
            queue = rows_to_execute(res, names, frame, lm.model.param_kind, partial)
        if not queue:
            break
        row = queue.pop(0)
        r = skills.execute(env, frame, row["skill"], tuple(row["pixel"]))
        episode.append((frame.rgb, r))
        steps.append({"step": len(steps) + 1, "skill": row["skill"], "planned_target": row["target"],
                      "pixel": list(r.pixel), "hit": r.target, "success": bool(r.success), "reason": r.reason})
    out = execute_steps(env, [], goal)
    out.update({"steps": steps, "replans": replans})
    return out
