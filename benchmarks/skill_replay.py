"""Replay the executed pixels of recorded eval trials under the current skills (open loop).

After a change to the skills (gentp_cli/sim/skills.py, sim/clearance.py) this says what the
change does to the episodes the eval ran: each selected trial's episode is reset and its
executed steps are run again at the same pixels, without planning; the outcome (per-step reasons,
goal) is compared with the recorded one. Trials that replanned chose their later pixels on the
frames of the recorded run, so a replay is exact only while the steps go as recorded.

    python benchmarks/skill_replay.py runs/reproduce-small/eval/rearrangement --which unreachable,success

prints one line per trial and the counts, and records ``replay.<task>.<which>.*`` in results.json.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from results import record  # noqa: E402

SELECTIONS = ("all", "unreachable", "success", "failure")


def selected(trial: dict, which: set[str]) -> bool:
    """Whether a trial with an execution falls in one of the selections."""
    steps = trial.get("execution") or []
    if not steps:
        return False
    return ("all" in which or ("success" in which and trial["success"])
            or ("failure" in which and not trial["success"])
            or ("unreachable" in which and any(s["reason"] == "unreachable" for s in steps)))


def replay(env, trial: dict, goal) -> dict:
    """Reset the trial's episode and run its executed steps at their pixels."""
    from gentp_cli.plan.execute import execute_steps
    from gentp_cli.sim.episode import reset_episode
    reset_episode(env, trial["episode"])
    rows = [{"step": s["step"], "skill": s["skill"], "target": s["planned_target"], "pixel": s["pixel"]}
            for s in trial["execution"]]
    return execute_steps(env, rows, goal)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("eval_dir", type=Path, help="an eval folder (holds trials.jsonl)")
    ap.add_argument("--which", default="all",
                    help=f"comma-separated trial selections: {', '.join(SELECTIONS)} (default all)")
    ap.add_argument("--no-record", action="store_true", help="print only; do not write results.json")
    args = ap.parse_args()
    which = {w.strip() for w in args.which.split(",") if w.strip()}
    if not which or which - set(SELECTIONS):
        ap.error(f"--which: {args.which!r}; valid: {', '.join(SELECTIONS)}")
    path = args.eval_dir / "trials.jsonl"
    if not path.is_file():
        sys.exit(f"{path}: no trials.jsonl (give an eval folder)")

    from gentp_cli.plan.evaluate import current_trials, read_trials
    from gentp_cli.sim.oracle_bench import make_env
    from gentp_cli.sim.spec import load_spec
    from gentp_cli.symbols import parse_goal
    trials = [t for t in current_trials(read_trials(path)) if selected(t, which)]
    if not trials:
        sys.exit(f"{path}: no trial with an execution in {sorted(which)}")
    task = trials[0]["task"]
    spec = load_spec(task)
    goal = parse_goal(spec.goal, spec.names)
    envs: dict[str, object] = {}
    flips, unreachable = Counter(), Counter()
    for t in trials:
        env = envs.setdefault(t["objects"], make_env(task, t["objects"]))
        ex = replay(env, t, goal)
        was, now = [s["reason"] for s in t["execution"]], [s["reason"] for s in ex["steps"]]
        flips[(bool(t["success"]), bool(ex["success"]))] += 1
        unreachable["was"] += was.count("unreachable")
        unreachable["now"] += now.count("unreachable")
        print(f"{t['method']} seed {t['train_seed']} {t['objects']} episode {t['episode']}: "
              f"{'success' if t['success'] else 'failure'} {was} -> "
              f"{'success' if ex['success'] else 'failure'} {now}", flush=True)
    summary = {"trials": len(trials), "to_success": flips[(False, True)], "to_failure": flips[(True, False)],
               "success_was": sum(v for (a, _), v in flips.items() if a),
               "success_now": sum(v for (_, b), v in flips.items() if b),
               "unreachable_steps_was": unreachable["was"], "unreachable_steps_now": unreachable["now"]}
    print(json.dumps(summary))
    if not args.no_record:
        cmd = "python benchmarks/skill_replay.py " + " ".join(sys.argv[1:])
        key = f"replay.{task}.{'+'.join(sorted(which))}"
        for name, value in summary.items():
            record(f"{key}.{name}", value, "steps" if name.startswith("unreachable") else "trials", cmd)


if __name__ == "__main__":
    main()
