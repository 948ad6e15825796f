"""Two planner settings on the same episodes: paired success, flips and a two-sided sign test.

Reads `gentp eval` folders (nothing is rerun). Trials of A and B are paired by (model, object set,
episode); only the pairs present on both sides count. Records, under ``--key`` (e.g.
``ablation.paired.rearrangement.ours-s0.frame``):
``<key>.{episodes,success_a,success_b,found_a,found_b,flips_to_success,flips_to_failure,sign_p,planning_s_a,planning_s_b}``
(successes and plans found as counts, planning time as the median seconds).

    python benchmarks/paired_ab.py --key ablation.paired.rearrangement.ours-s0.frame \\
        --a runs/eval18/merge40 --b runs/eval18/frame-merge [--method ours] [--model-contains s0]
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.results import record  # noqa: E402
from gentp_cli.plan.evaluate import current_trials, read_trials  # noqa: E402
from gentp_cli.report.stats import sign_test  # noqa: E402


def load(folders: list[Path], method: str | None, contains: str | None) -> dict[tuple, dict]:
    """(model, objects, episode) -> the current trial, over ``folders`` (a later folder wins)."""
    out = {}
    for f in folders:
        for t in current_trials(read_trials(f / "trials.jsonl")):
            if (method is None or t["method"] == method) and (contains is None or contains in t["model"]):
                out[(str(Path(t["model"]).resolve()), t["objects"], t["episode"])] = t
    return out


def compare(a: dict[tuple, dict], b: dict[tuple, dict]) -> dict[str, float]:
    """Paired figures over the episodes both sides ran."""
    keys = sorted(set(a) & set(b))
    if not keys:
        raise SystemExit("no episode was run on both sides")
    up = sum(b[k]["success"] and not a[k]["success"] for k in keys)
    down = sum(a[k]["success"] and not b[k]["success"] for k in keys)
    return {"episodes": len(keys), "success_a": sum(a[k]["success"] for k in keys),
            "success_b": sum(b[k]["success"] for k in keys), "found_a": sum(bool(a[k]["found"]) for k in keys),
            "found_b": sum(bool(b[k]["found"]) for k in keys), "flips_to_success": up, "flips_to_failure": down,
            "sign_p": round(sign_test(up, down), 4),
            "planning_s_a": round(statistics.median(a[k]["planning_s"] for k in keys), 2),
            "planning_s_b": round(statistics.median(b[k]["planning_s"] for k in keys), 2)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--a", type=Path, nargs="+", required=True, help="eval folders of setting A")
    ap.add_argument("--b", type=Path, nargs="+", required=True, help="eval folders of setting B")
    ap.add_argument("--key", required=True, help="results.json key prefix")
    ap.add_argument("--method", default=None, help="only trials of this method")
    ap.add_argument("--model-contains", default=None, help="only trials whose model path contains this")
    ap.add_argument("--dry-run", action="store_true", help="print, record nothing")
    o = ap.parse_args()
    got = compare(load(o.a, o.method, o.model_contains), load(o.b, o.method, o.model_contains))
    print(", ".join(f"{k} {v}" for k, v in got.items()))
    if o.dry_run:
        return
    cmd = " ".join(["python benchmarks/paired_ab.py"] + sys.argv[1:])
    for k, v in got.items():
        unit = "p" if k == "sign_p" else "s (median)" if k.startswith("planning") else "episodes"
        record(f"{o.key}.{k}", v, unit, cmd)


if __name__ == "__main__":
    main()
