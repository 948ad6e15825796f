"""What an exploration dataset holds for its task's goal: successful steps, and the steps that made
each goal literal hold, and the releases of an object whose state flag was on.

For every dataset (``gentp gen-data explore`` output) counts the steps, the successful ones, the
picks aimed at a fixture, for every literal of the task's goal the steps after which it holds and
before which it did not (from the ground-truth labels), and for every prefix of the task's oracle
plan how often its steps succeeded one after another (``gentp data inspect --plan``). Records
``diag.explore.<task>.<label>.{steps, ok_steps, fixture_picks, flagged_releases, flagged_releases_ok,
goal.<literal>, goal.all, oracle.<k>}`` (``flagged_releases``: places and pours while holding an
object that is Cooked or Soaked) where the label names the dataset's trajectories per layout (or
``--episodes``), its ``skill_choice``, a ``target_choice`` other than uniform, a ``floor_share``, a
``held_tilt`` and a ``start_flags`` other than 0 (e.g. ``300traj-uniform``, ``30traj-thompson-success``,
``300traj-thompson-floor0.5``, ``300traj-thompson-held-tilt1.2``, ``300traj-thompson-start0.5``). ``--task`` counts another task's goal and oracle on the same
environment's data (Cleaning's on Rearrangement's), keyed by that task.

    python benchmarks/explore_stats.py runs/exp200/data/explore-rearrangement [more datasets] [--episodes 90] [--task cleaning]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.results import record  # noqa: E402
from gentp_cli.data.explore import RELEASE_SKILLS  # noqa: E402
from gentp_cli.data.plan_coverage import plan_coverage  # noqa: E402
from gentp_cli.data.schema import FIXTURES, FLAGS, SKILLS  # noqa: E402
from gentp_cli.plan.effects import trajectory_atoms  # noqa: E402
from gentp_cli.plan.symbolic import GoalMask, atom_keys  # noqa: E402
from gentp_cli.sim.spec import load_spec  # noqa: E402
from gentp_cli.symbols import parse_goal  # noqa: E402

#: The predicates of the state flags a kitchen rule turns on ("cooked" -> Cooked, "soaked" -> Soaked).
FLAG_PREDICATES = tuple(f.capitalize() for f in FLAGS)


def _key(literal) -> str:
    """'goal.OnTop(B,sink)' for the literal OnTop(B, sink)."""
    return "goal." + str(literal).replace(" ", "")


def goal_events(root: Path, episodes: int | None = None, task: str | None = None) -> tuple[dict, dict]:
    """A dataset (its first ``episodes`` trajectories) -> (its manifest config, counts: steps,
    ok_steps, fixture_picks, goal literal -> steps making it hold, ``goal.all`` -> steps making the
    whole goal hold, oracle prefix -> successful runs); the goal and oracle of ``task`` (a task of
    the same environment; default the dataset's)."""
    config = json.loads((root / "manifest.json").read_text())["config"]
    spec = load_spec(task or config["task"])
    names = list(spec.names)
    goal = parse_goal(spec.goal, names)
    gm = GoalMask.build(goal, names)
    fixtures = [k for k, nm in enumerate(names) if nm in FIXTURES]
    keys = atom_keys(names)
    held_cols = [keys.index(f"InHand({nm})") for nm in names]
    flag_cols = [[keys.index(f"{p}({nm})") for p in FLAG_PREDICATES] for nm in names]
    release = [SKILLS.index(s) for s in RELEASE_SKILLS]
    counts = {"steps": 0, "ok_steps": 0, "fixture_picks": 0, "flagged_releases": 0, "flagged_releases_ok": 0,
              **{_key(lit): 0 for lit in goal.literals}, "goal.all": 0}
    for g, order, atoms in trajectory_atoms(root, names):
        if episodes is not None and int(g.attrs["episode_id"]) >= episodes:
            continue
        holds = atoms[:, gm.index] == gm.value                                # (T + 1, literals)
        counts["steps"] += len(atoms) - 1
        counts["ok_steps"] += int(np.sum(g["success"][()]))
        picks = g["actions/skill"][()] == SKILLS.index("pick")
        counts["fixture_picks"] += int(np.sum(picks & np.isin(g["actions/target"][()], [order[k] for k in fixtures])))
        flagged = np.isin(g["actions/skill"][()], release) & np.any(
            [atoms[:-1, h] & atoms[:-1, f].any(1) for h, f in zip(held_cols, flag_cols)], axis=0)
        counts["flagged_releases"] += int(flagged.sum())
        counts["flagged_releases_ok"] += int(np.sum(flagged & g["success"][()]))
        for k, lit in enumerate(goal.literals):
            counts[_key(lit)] += int(np.sum(holds[1:, k] & ~holds[:-1, k]))
        whole = holds.all(1)
        counts["goal.all"] += int(np.sum(whole[1:] & ~whole[:-1]))
    oracle = [(st.skill, st.target) for st in spec.oracle]
    if oracle:
        cov = plan_coverage(root, oracle, names, episodes=episodes)
        counts.update({f"oracle.{k + 1}": v for k, v in enumerate(cov.succeeded)})
    return config, counts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("datasets", type=Path, nargs="+")
    ap.add_argument("--episodes", type=int, default=None,
                    help="count only trajectories 0..N-1 (N / layouts per layout; every layout alike)")
    ap.add_argument("--task", default=None,
                    help="count the goal and oracle of this task of the same environment (cleaning on "
                         "Rearrangement data); default the dataset's own")
    a = ap.parse_args()
    for root in a.datasets:
        config, counts = goal_events(root, a.episodes, a.task)
        task = a.task or config["task"]
        per_layout = config["trajectories"] if a.episodes is None else a.episodes // max(1, len(config["layouts"]))
        label = f"{per_layout}traj-{config.get('skill_choice', 'uniform')}"
        if config.get("target_choice", "uniform") != "uniform":
            label += f"-{config['target_choice']}"
        if config.get("floor_share"):
            label += f"-floor{config['floor_share']:g}"
        if config.get("held_tilt"):
            label += f"-held-tilt{config['held_tilt']:g}"
        if config.get("start_flags"):
            label += f"-start{config['start_flags']:g}"
        print(f"{root} ({task}, {label}): " + ", ".join(f"{k} {v}" for k, v in counts.items()))
        extra = (f" --episodes {a.episodes}" if a.episodes is not None else "") + (f" --task {a.task}" if a.task else "")
        for k, v in counts.items():
            note = ("steps after which the whole goal holds and before which it did not" if k == "goal.all"
                    else "steps after which the goal literal holds and before which it did not" if k.startswith("goal.")
                    else "places and pours holding a Cooked or Soaked object (_ok: that succeeded)"
                    if k.startswith("flagged_releases") else f"runs of the oracle plan's first {k.split('.')[1]} steps, all succeeding"
                    if k.startswith("oracle.") else None)
            record(f"diag.explore.{task}.{label}.{k}", v, "steps",
                   f"python benchmarks/explore_stats.py {root}{extra}", note)


if __name__ == "__main__":
    main()
