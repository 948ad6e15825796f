"""How much of a skill's effect a trained transition model predicts, beside the "nothing changes" baseline.

For each checkpoint (``gentp train transition`` output) evaluates its held-out validation
trajectories: 1-step predicate accuracy of the model and of the copy baseline (next state =
decoded current state), and accuracy on the atoms that actually change (the copy baseline gets
0 there by construction). Records ``train.<preset>.transition.<method>.<task>.{changed_acc_1step, copy_acc_1step}`` and,
for checkpoints not trained by train_bench.py (e.g. by ``gentp experiment reproduce``), also
``pred_acc_1step``, ``pred_acc_multistep``, ``pred_f1_*`` and ``wall_s`` (the sum of the epochs'
wall times in its metrics.json) with ``--all``.

    python benchmarks/transition_diag.py CKPT [CKPT ...]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.results import record  # noqa: E402
from gentp_cli.plan.planner import load_planner_model  # noqa: E402
from gentp_cli.train.frames import load_trajectories, open_checked  # noqa: E402
from gentp_cli.train.metrics import PredicateCounter  # noqa: E402
from gentp_cli.train.transition import evaluate_trajectories  # noqa: E402


def load_checkpoint(ck: Path):
    """A transition checkpoint folder -> (its config, the loaded model, its exploration trajectories)."""
    cfg = json.loads((ck / "config.json").read_text())
    lm = load_planner_model(ck, cfg["task"], 0)
    rc = lm.model.rep.cfg
    trajs = load_trajectories(open_checked(Path(cfg["data"]["root"]), "explore"), rc.input_size, rc.max_objects,
                              cfg["train"].get("per_layout", 0))
    return cfg, lm.model, trajs


@torch.no_grad()
def copy_accuracy(model, trajs, ids) -> float:
    """1-step accuracy of predicting the next state as the decoded current one."""
    c = PredicateCounter()
    for i in ids:
        frames, _ = trajs.window_batch(np.asarray([[i, 0]]), int(trajs.length[i]), "cpu")
        for t in range(len(frames) - 1):
            c.update(*model.decode_symbols(model.encode(frames[t])), frames[t + 1])
    return c.summary()["acc"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("models", type=Path, nargs="+")
    ap.add_argument("--all", action="store_true", help="also record accuracy, F1 and wall time")
    a = ap.parse_args()
    torch.set_num_threads(1)
    for ck in a.models:
        cfg, model, trajs = load_checkpoint(ck)
        task, method, preset = cfg["task"], cfg["method"], cfg["preset"]
        ids = np.asarray(cfg["val_trajectories"])
        m = evaluate_trajectories(model, trajs, ids, "cpu")
        copy = copy_accuracy(model, trajs, ids)
        print(f"{method} {task}: acc {m['pred_acc_1step']:.4f} (copy baseline {copy:.4f}), "
              f"changed atoms {m['changed_acc_1step']:.4f}")
        cmd = f"python benchmarks/transition_diag.py {ck}"
        key = f"train.{preset}.transition.{method}.{task}"
        record(f"{key}.changed_acc_1step", round(m["changed_acc_1step"], 4), "fraction", cmd,
               "accuracy on the atoms whose value changes in the step (the copy baseline scores 0)")
        record(f"{key}.copy_acc_1step", round(copy, 4), "fraction", cmd,
               "1-step predicate accuracy of predicting 'nothing changes' (compare pred_acc_1step)")
        if a.all:
            for src, name in (("pred_acc_1step", "pred_acc_1step"), ("pred_acc_multistep", "pred_acc_multistep"),
                              ("1step/f1", "pred_f1_1step"), ("multistep/f1", "pred_f1_multistep")):
                record(f"{key}.{name}", round(float(m[src]), 4), "fraction", cmd)
            hist = json.loads((ck / "metrics.json").read_text())["history"]
            record(f"{key}.wall_s", round(sum(h["wall_s"] for h in hist), 1), "s", cmd,
                   f"sum of the {len(hist)} epochs' wall times (train + validation), from metrics.json")


if __name__ == "__main__":
    main()
