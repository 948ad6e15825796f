"""How often a pick of an open container (bowl, pan) succeeds, by how high on it the clicked point lies.

Over an exploration dataset's picks of a container that was not held, the clicked 3D point's height
within the container's box (0: its lowest point, 1: its rim) puts each pick in a band -- ``floor``
(below 0.3), ``wall`` (0.3-0.7) or ``rim`` (above 0.7) -- and counts the picks and their outcomes
(the skill's reason). A top-down grasp at a cavity floor can close on nothing or be stopped by the
floor; the learned planners pick containers at whatever pixel their model rates best, so this says
what share of such picks the skill itself turns into failures. Records
``diag.container_pick.<task>.<category>.<band>.{picks,ok}`` (``ok``: the share that succeeded).
Reads the data only; the outcomes are those of the simulator the data was generated with.

    python benchmarks/container_pick_diag.py runs/reproduce-small/data/explore-cooking [more datasets]
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.results import record  # noqa: E402
from gentp_cli.data.schema import SKILLS  # noqa: E402
from gentp_cli.sim.state import CONTAINERS  # noqa: E402

BANDS = ((0.3, "floor"), (0.7, "wall"), (np.inf, "rim"))


def band(z: float, lo: float, hi: float) -> str:
    """The band of a point at height ``z`` on a box from ``lo`` to ``hi`` (m)."""
    frac = (z - lo) / max(hi - lo, 1e-6)
    return next(name for top, name in BANDS if frac <= top)


def container_picks(root: Path) -> dict[tuple[str, str], Counter]:
    """(container category, band) -> Counter of the pick outcomes (reasons) over the dataset."""
    from gentp_cli.data.reader import decode, open_dataset
    ds = open_dataset(root, "explore", verify=False)
    out: dict[tuple[str, str], Counter] = {}
    pick = SKILLS.index("pick")
    for rec in ds.records():
        with ds.open(rec) as h5:
            for i in range(rec["start"], rec["stop"]):
                g = h5[f"traj_{i}"]
                cats = decode(g["objects/categories"][()])
                skill, target = g["actions/skill"][()], g["actions/target"][()]
                point, held, boxes = g["actions/point"][()], g["state/held"][()], g["state/boxes"][()]
                reasons = decode(g["reason"][()])
                for t in np.nonzero((skill == pick) & (target >= 0) & (held[:-1] < 0))[0]:
                    k = int(target[t])
                    if k >= len(cats) or cats[k] not in CONTAINERS or not np.isfinite(point[t, 2]):
                        continue                         # not a container, or no depth at the pixel
                    lo, hi = boxes[t, k, 0, 2], boxes[t, k, 1, 2]
                    out.setdefault((cats[k], band(float(point[t, 2]), lo, hi)), Counter())[reasons[t]] += 1
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", type=Path, nargs="+", help="exploration datasets (gentp gen-data explore)")
    a = ap.parse_args()
    for root in a.data:
        task = json.loads((root / "manifest.json").read_text())["config"]["task"]
        cmd = f"python benchmarks/container_pick_diag.py {root}"
        for (cat, b), c in sorted(container_picks(root).items()):
            n = sum(c.values())
            top = ", ".join(f"{r} {v}" for r, v in c.most_common(3))
            print(f"{task} {cat:5s} {b:5s} picks {n:4d} ok {c['ok'] / n:.2f} ({top})")
            record(f"diag.container_pick.{task}.{cat}.{b}.picks", n, "picks", cmd)
            record(f"diag.container_pick.{task}.{cat}.{b}.ok", round(c["ok"] / n, 4), "fraction", cmd, top)


if __name__ == "__main__":
    main()
