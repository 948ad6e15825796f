"""Run a plan in the simulator and judge it by the ground-truth predicates.

Each planned step becomes a pixel of the *current* observation: Ours' parameter is a pixel;
a DAF parameter (a 3D point) is projected to the nearest pixel. ``skills.execute`` never raises;
a failed skill is reported and execution goes on (the goal decides success).
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

from ..sim import skills
from ..symbols import Goal, evaluate


def execute_steps(env, rows: Sequence[dict[str, Any]], goal: Goal,
                  on_step: Callable[[int, Any, Any], None] | None = None) -> dict[str, Any]:
    """rows (from :func:`~.planner.step_rows`) -> per-step outcome and ``success`` (goal holds at the end)."""
    outcomes = []
    for i, row in enumerate(rows):
        frame = env.observe()
        res = skills.execute(env, frame, row["skill"], tuple(row["pixel"]))
        outcomes.append({"step": row["step"], "skill": row["skill"], "planned_target": row["target"],
                         "pixel": list(res.pixel), "hit": res.target, "success": bool(res.success),
                         "reason": res.reason})
        if on_step is not None:
            on_step(i, frame, res)
    truth = evaluate(env.symbolic_state(), env.task.names)
    return {"steps": outcomes, "success": bool(goal.satisfied(truth)),
            "final_true_atoms": sorted(k for k, v in truth.items() if v)}


def goal_holds(env, goal: Goal) -> bool:
    """Whether the goal holds in the env's true state now."""
    return bool(goal.satisfied(evaluate(env.symbolic_state(), env.task.names)))
