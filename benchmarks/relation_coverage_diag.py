"""Which object relations does exploration reach that the pretraining frames (almost) never show?

Counts, per (category of x, category or fixture of y, OnTop(x, y), Inside(x, y)) with at least one
of the two true, such pairs per exploration state and per pretraining frame, and flags the
relations with at least ``--min-share`` per exploration state and under a tenth of that in
pretraining: the states the representation was never taught to read. It found the
microwave's roof (thirty-ninth session: OnTop and not Inside in 314 Rearrangement exploration
states, 3 pretraining pairs) and, on Cooking, a bowl on or in the pan and the pan on a bowl
(containers are never stacked in pretraining scenes).

    python benchmarks/relation_coverage_diag.py EXPLORE_DATA PRETRAIN_DATA [--min-share 0.005]
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

import h5py
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from gentp_cli.data.schema import FIXTURES  # noqa: E402
from gentp_cli.symbols import BINARY  # noqa: E402

ON, IN = BINARY.index("OnTop"), BINARY.index("Inside")


def _kinds(categories: np.ndarray, names: np.ndarray) -> list[str]:
    """A slot's kind: its category, or the fixture's name (empty for a padded slot)."""
    cats, nms = [c.decode() for c in categories], [n.decode() for n in names]
    return [n if c == "fixture" else (c if n else "") for c, n in zip(cats, nms)]


def count(files: list[Path]) -> tuple[Counter, int]:
    """Relation counts over every time point of the shards ``files`` (trajectories or frames), and
    the number of time points."""
    rel: Counter = Counter()
    points = 0
    for f in files:
        with h5py.File(f, "r") as h:
            groups = [h[k] for k in h if k.startswith("traj_")] or [h]
            for g in groups:
                lab = g["labels/binary"][()]
                cats, names = g["objects/categories"][()], g["objects/names"][()]
                for t in range(lab.shape[0]):
                    points += 1
                    kinds = _kinds(*((cats, names) if cats.ndim == 1 else (cats[t], names[t])))
                    for a, ka in enumerate(kinds):
                        if not ka or ka in FIXTURES:
                            continue
                        for b, kb in enumerate(kinds):
                            on, inside = lab[t, a, b, ON], lab[t, a, b, IN]
                            if a != b and kb and on >= 0 and (on or inside):
                                rel[(ka, kb, f"OnTop {int(on)} Inside {int(inside)}")] += 1
    return rel, points


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("explore", type=Path, help="an exploration dataset folder")
    ap.add_argument("pretrain", type=Path, help="a pretraining dataset folder")
    ap.add_argument("--min-share", type=float, default=0.005,
                    help="flag relations with at least this many pairs per exploration state")
    a = ap.parse_args()
    (e, ne), (p, np_) = (count(sorted((d / "train").glob("*.h5"))) for d in (a.explore, a.pretrain))
    print(f"{ne} exploration states, {np_} pretraining frames; pairs in the relation per state / frame")
    for key in sorted(set(e) | set(p)):
        fe, fp = e.get(key, 0) / max(ne, 1), p.get(key, 0) / max(np_, 1)
        flag = "  <<< rare in pretraining" if fe >= a.min_share and fp < fe / 10 else ""
        print(f"{key[0]:>10} {key[1]:>10} {key[2]}: explore {fe:.4f}  pretrain {fp:.4f}{flag}")


if __name__ == "__main__":
    main()
