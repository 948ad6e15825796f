"""What an exploration dataset holds for its task's goal: successful steps, and the steps that made
each goal literal hold.

For every dataset (``gentp gen-data explore`` output) counts the steps, the successful ones, and
for every literal of the task's goal the steps after which it holds and before which it did not
(from the ground-truth labels). Records ``diag.explore.<task>.<label>.{steps, ok_steps,
goal.<literal>}`` where the label names the dataset's trajectories per layout and its
``skill_choice`` (e.g. ``300traj-uniform``).

    python benchmarks/explore_stats.py runs/exp200/data/explore-rearrangement [more datasets]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.results import record  # noqa: E402
from gentp_cli.plan.effects import trajectory_atoms  # noqa: E402
from gentp_cli.plan.symbolic import GoalMask  # noqa: E402
from gentp_cli.sim.spec import load_spec  # noqa: E402
from gentp_cli.symbols import parse_goal  # noqa: E402


def _key(literal) -> str:
    """'goal.OnTop(B,sink)' for the literal OnTop(B, sink)."""
    return "goal." + str(literal).replace(" ", "")


def goal_events(root: Path) -> tuple[dict, dict]:
    """A dataset -> (its manifest config, counts: steps, ok_steps and goal literal -> steps making it hold)."""
    config = json.loads((root / "manifest.json").read_text())["config"]
    spec = load_spec(config["task"])
    names = list(spec.names)
    goal = parse_goal(spec.goal, names)
    gm = GoalMask.build(goal, names)
    counts = {"steps": 0, "ok_steps": 0, **{_key(lit): 0 for lit in goal.literals}}
    for g, _, atoms in trajectory_atoms(root, names):
        holds = atoms[:, gm.index] == gm.value                                # (T + 1, literals)
        counts["steps"] += len(atoms) - 1
        counts["ok_steps"] += int(np.sum(g["success"][()]))
        for k, lit in enumerate(goal.literals):
            counts[_key(lit)] += int(np.sum(holds[1:, k] & ~holds[:-1, k]))
    return config, counts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("datasets", type=Path, nargs="+")
    a = ap.parse_args()
    for root in a.datasets:
        config, counts = goal_events(root)
        label = f"{config['trajectories']}traj-{config.get('skill_choice', 'uniform')}"
        print(f"{root} ({config['task']}, {label}): " + ", ".join(f"{k} {v}" for k, v in counts.items()))
        for k, v in counts.items():
            record(f"diag.explore.{config['task']}.{label}.{k}", v, "steps",
                   f"python benchmarks/explore_stats.py {root}",
                   "steps after which the goal literal holds and before which it did not" if k.startswith("goal.")
                   else None)


if __name__ == "__main__":
    main()
