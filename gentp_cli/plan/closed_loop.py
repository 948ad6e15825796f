"""Open-loop execution of a plan, or ``--replan``: re-encode the real observation after every
executed skill and search again from it (closed loop), within the same step budget."""

from __future__ import annotations

from dataclasses import replace
from typing import Any, Sequence

from ..sim import skills
from ..symbols import Goal
from .execute import execute_steps, goal_holds
from .planner import SearchConfig, plan_from_frame, step_rows


def execute_or_replan(env, lm, names: Sequence[str], goal: Goal, rows: list[dict], cfg, search: SearchConfig,
                      episode: list, n_roles: int | None = None) -> dict[str, Any]:
    """Execute ``rows`` (open loop) or, with ``cfg.replan``, replan after each step; ``episode``
    receives (rgb (H,W,3), SkillResult) per executed step for the recording."""
    if not cfg.replan:
        return execute_steps(env, rows, goal, lambda i, f, r: episode.append((f.rgb, r)))
    steps, replans = [], 0
    for k in range(search.max_depth):
        if goal_holds(env, goal):
            break
        frame = env.observe()
        if k > 0:
            res, _ = plan_from_frame(lm, frame, names, goal, cfg.sampler,
                                     replace(search, max_depth=search.max_depth - k), cfg.seed, n_roles=n_roles)
            replans += 1
            if not res.found or not res.plan:
                break
            rows = step_rows(res, names, frame, lm.model.param_kind)
        if not rows:
            break
        row = rows[0]
        r = skills.execute(env, frame, row["skill"], tuple(row["pixel"]))
        episode.append((frame.rgb, r))
        steps.append({"step": k + 1, "skill": row["skill"], "planned_target": row["target"], "pixel": list(r.pixel),
                      "hit": r.target, "success": bool(r.success), "reason": r.reason})
    out = execute_steps(env, [], goal)
    out.update({"steps": steps, "replans": replans})
    return out
