"""Are Cooked and Soaked visible in the pretraining frames? A linear probe on the mean colour.

For every food (Cooked) and towel (Soaked) slot with visible pixels, the mean RGB inside its true
mask is a 3-vector; a logistic regression fitted on the train split is scored on the val split.
Beside it, each given representation's F1 for the same predicate (from a `gentp train pretrain`
checkpoint's metrics.json, last epoch, Seen validation). A probe near 1.0 with an F1 near 0 says
the colour is in the image and the representation does not learn it. Records
``diag.state_colour.<predicate>.probe_acc`` and ``diag.state_colour.<predicate>.f1.<rep folder name>``.

    python benchmarks/state_colour_diag.py runs/exp300/data/pretrain runs/exp300/train/rep-hybrid-s0 \
        runs/exp300/train/rep-hybrid-stats-s0
"""

from __future__ import annotations

import argparse
import glob
import json
import sys
from pathlib import Path

import h5py
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.results import record  # noqa: E402

#: predicate -> (its column in labels/unary, the category that can have it)
STATES = {"Cooked": (0, "food"), "Soaked": (1, "towel")}


def mean_colours(split: Path, column: int, category: str) -> tuple[np.ndarray, np.ndarray]:
    """(M, 3) mean RGB in [0, 1] inside each visible mask of ``category``, and its (M,) label."""
    xs, ys = [], []
    for f in sorted(glob.glob(str(split / "*.h5"))):
        with h5py.File(f, "r") as h:
            cats = np.vectorize(lambda c: c.decode() if isinstance(c, bytes) else str(c))(h["objects/categories"][:])
            labels = h["labels/unary"][:, :, column]
            for i, j in zip(*np.nonzero(cats == category)):
                mask = h["obs/masks"][i, j]
                if mask.any() and labels[i, j] >= 0:
                    xs.append(h["obs/rgb"][i][mask].mean(axis=0) / 255.0)
                    ys.append(labels[i, j])
    return np.array(xs), np.array(ys, dtype=float)


def fit_logistic(x: np.ndarray, y: np.ndarray, steps: int = 3000, lr: float = 1.0) -> np.ndarray:
    """Weights (4,) of a logistic regression on standardized x (M, 3) with a bias, by gradient descent."""
    xb = np.hstack([x, np.ones((len(x), 1))])
    w = np.zeros(xb.shape[1])
    for _ in range(steps):
        p = 1 / (1 + np.exp(-xb @ w))
        w -= lr * xb.T @ (p - y) / len(y)
    return w


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", type=Path, help="pretraining dataset (gen-data pretrain)")
    ap.add_argument("reps", type=Path, nargs="*", help="representation checkpoints whose F1 to show beside")
    a = ap.parse_args()
    hists = {r.name: json.loads((r / "metrics.json").read_text())["history"][-1] for r in a.reps}
    cmd = " ".join(["python benchmarks/state_colour_diag.py", str(a.data), *map(str, a.reps)])
    for pred, (col, cat) in STATES.items():
        xt, yt = mean_colours(a.data / "train", col, cat)
        xv, yv = mean_colours(a.data / "val", col, cat)
        mu, sd = xt.mean(axis=0), xt.std(axis=0) + 1e-9
        w = fit_logistic((xt - mu) / sd, yt)
        acc = float((((np.hstack([(xv - mu) / sd, np.ones((len(xv), 1))]) @ w) > 0) == (yv > 0.5)).mean())
        note = f"{len(yt)} train / {len(yv)} val {cat} slots, {int(yt.sum())} / {int(yv.sum())} {pred}"
        print(f"{pred}: mean-colour probe acc {acc:.3f} ({note})")
        record(f"diag.state_colour.{pred}.probe_acc", round(acc, 3), "accuracy (val)", cmd, note)
        for name, hist in hists.items():
            f1 = float(hist[f"seen/f1/{pred}"])
            print(f"  {name}: F1 {f1:.3f}")
            record(f"diag.state_colour.{pred}.f1.{name}", round(f1, 3), "F1 (seen val, last epoch)", cmd)


if __name__ == "__main__":
    main()
