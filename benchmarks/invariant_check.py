"""Do the planner's physical invariants hold on real states? Violations over a dataset's labels.

The planner drops predicted states that violate an invariant of plan/invariants.py; that is only
sound if no true state does. For every time point of each given dataset (pretraining frames of
both splits, every state of every exploration trajectory) the stored ground-truth labels are
checked. Records ``diag.invariants.<dataset folder name>.states`` and
``diag.invariants.<dataset folder name>.violations`` (states violating any invariant; the note
gives the count per invariant).

    python benchmarks/invariant_check.py runs/exp300/data/pretrain runs/exp300/data/explore-rearrangement
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path
from typing import Iterator


sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.results import record  # noqa: E402
from gentp_cli.data.reader import open_dataset  # noqa: E402
from gentp_cli.plan.invariants import NAMES, Invariants, label_truth  # noqa: E402


def states(root: Path) -> Iterator[dict]:
    """Every labelled time point of the dataset at ``root``."""
    ds = open_dataset(root)
    if ds.kind == "pretrain":
        for split in ds.splits:
            yield from ds.frames(split)
    else:
        for t in ds.trajectories():
            yield from t["states"]


def count(root: Path) -> tuple[int, Counter]:
    """(states, invariant name -> states violating it; key "any" for the union)."""
    n, bad = 0, Counter()
    for s in states(root):
        n += 1
        roles = sum(c != "fixture" for c in s["categories"])
        broken = Invariants.build(len(s["names"]), roles).explain(label_truth(s["unary"], s["binary"]))
        bad.update(broken)
        bad["any"] += bool(broken)
    return n, bad


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("datasets", nargs="+", type=Path)
    a = ap.parse_args()
    cmd = "python benchmarks/invariant_check.py " + " ".join(map(str, a.datasets))
    for root in a.datasets:
        n, bad = count(root)
        per = ", ".join(f"{k} {bad[k]}" for k in NAMES)
        print(f"{root}: {n} states, {bad['any']} violate an invariant ({per})")
        key = f"diag.invariants.{root.name}"
        record(f"{key}.states", n, "states", cmd)
        record(f"{key}.violations", bad["any"], "states", cmd, note=f"per invariant: {per}")


if __name__ == "__main__":
    main()
