"""How well a transition checkpoint's representation reads the real frames of its exploration data.

The representation is pretrained on static scenes and frozen; the planner decodes real frames
with it at the root (and after every step with ``--replan``), and the skill preconditions read
the hand from it. For every ``--every``-th trajectory of the checkpoint's exploration data each
stored state is encoded and decoded, and accuracy and F1 per predicate are computed against the
ground-truth labels. Records ``diag.rep_on_explore.<task>.<method>.f1.<predicate>`` and the
positive count ``.positives.<predicate>``.

    python benchmarks/rep_on_explore_diag.py runs/exp200/train/rearrangement-ts-ours-s0
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.results import record  # noqa: E402
from benchmarks.transition_diag import load_checkpoint  # noqa: E402
from gentp_cli.train.metrics import PredicateCounter  # noqa: E402


@torch.no_grad()
def read_states(model, trajs, every: int) -> PredicateCounter:
    """Decode every state of every ``every``-th trajectory; the per-predicate confusion counts."""
    c = PredicateCounter()
    for i in range(0, len(trajs.length), every):
        frames, _ = trajs.window_batch(np.asarray([[i, 0]]), int(trajs.length[i]), "cpu")
        for f in frames:
            c.update(*model.decode_symbols(model.encode(f)), f)
    return c


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("model", type=Path)
    ap.add_argument("--every", type=int, default=10, help="use every N-th trajectory")
    a = ap.parse_args()
    torch.set_num_threads(1)
    cfg, model, trajs = load_checkpoint(a.model)
    c = read_states(model, trajs, a.every)
    s = c.summary()
    key = f"diag.rep_on_explore.{cfg['task']}.{cfg['method']}"
    cmd = f"python benchmarks/rep_on_explore_diag.py {a.model} --every {a.every}"
    for p, name in enumerate(c.names):
        pos = int(c.conf[p][1].sum())
        if f"f1/{name}" not in s or pos == 0:              # no true atom: F1 says nothing
            continue
        print(f"{name}: acc {s[f'acc/{name}']:.3f}, F1 {s[f'f1/{name}']:.3f} ({pos} true atoms)")
        record(f"{key}.f1.{name}", round(s[f"f1/{name}"], 4), "fraction", cmd,
               f"frozen representation of {a.model} on the real frames of its exploration data")
        record(f"{key}.positives.{name}", pos, "atoms", cmd)


if __name__ == "__main__":
    main()
