"""``--retries K`` against the same eval's trials without it: paired success on the same episodes.

A trial in which no executed step failed runs exactly as without retries (the retry code path is
only entered after a failed step), so only the trials with a failed step are rerun (successes too), with their own
recorded settings plus ``retries=K``; the others keep their recorded outcome. ``--control N``
reruns the first N of those trials with ``retries=0`` as recorded, to check that a rerun
reproduces its record (the simulator and the search are deterministic per episode).

Records under ``--key`` (e.g. ``ablation.retries.rearrangement.ours-floor0.5``):
``<key>.{episodes,success_a,success_b,rerun,flips_to_success,flips_to_failure,control_reproduced}``.

    python benchmarks/retry_ab.py --eval runs/nov30/eval/rearrangement --retries 1 \\
        --key ablation.retries.rearrangement.ours-floor0.5 [--model-contains s0] [--control 2]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.results import record  # noqa: E402
from gentp_cli.plan.evaluate import current_trials, job_of_trial, read_trials, run_trial  # noqa: E402


def had_failed_step(trial: dict) -> bool:
    """Did any executed step of ``trial`` fail?"""
    return any(not s["success"] for s in trial.get("execution") or [])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--eval", type=Path, required=True, help="A gentp eval results folder (trials.jsonl).")
    ap.add_argument("--retries", type=int, default=1)
    ap.add_argument("--key", required=True)
    ap.add_argument("--model-contains", default=None, help="Only the trials whose model path contains this.")
    ap.add_argument("--control", type=int, default=1, help="Failed-step trials rerun without retries as a check.")
    ap.add_argument("--out", type=Path, default=None, help="Write the rerun trials here (JSON lines).")
    a = ap.parse_args()
    trials = [t for t in current_trials(read_trials(a.eval / "trials.jsonl"))
              if (a.model_contains is None or a.model_contains in t["model"]) and not t.get("retries")]
    todo = [t for t in trials if had_failed_step(t)]
    print(f"{len(trials)} trials, {len(todo)} with a failed step: rerunning them with --retries {a.retries}")
    new, reproduced, t0 = {}, 0, time.perf_counter()
    for i, t in enumerate(todo):
        if i < a.control:
            reproduced += int(run_trial(job_of_trial(t, retries=0))["execution"] == t["execution"])
        r = run_trial(job_of_trial(t, retries=a.retries))
        new[t["id"]] = r
        if a.out:
            with a.out.open("a") as f:
                f.write(json.dumps(r) + "\n")
        print(f"[{i + 1}/{len(todo)}] {t['objects']} ep {t['episode']}: retried {r.get('retried', 0)} -> "
              f"{'success' if r['success'] else 'failure'} ({time.perf_counter() - t0:.0f} s)", flush=True)
    before = sum(t["success"] for t in trials)
    after = sum(new[t["id"]]["success"] if t["id"] in new else t["success"] for t in trials)
    up = sum(new[t["id"]]["success"] and not t["success"] for t in todo)
    down = sum(t["success"] and not new[t["id"]]["success"] for t in todo)
    cmd = " ".join(["python", "benchmarks/retry_ab.py"] + sys.argv[1:])
    for name, v in {"episodes": len(trials), "success_a": before, "success_b": after, "rerun": len(todo),
                    "flips_to_success": up, "flips_to_failure": down,
                    "control_reproduced": f"{reproduced}/{min(a.control, len(todo))}"}.items():
        record(f"{a.key}.{name}", v, "count" if name != "control_reproduced" else "trials", cmd)
    print(f"success {before} -> {after} of {len(trials)} (control reproduced {reproduced}/{min(a.control, len(todo))})")


if __name__ == "__main__":
    main()
