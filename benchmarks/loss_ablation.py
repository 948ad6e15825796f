"""Transition-loss ablation: the paper's loss vs 10x predicate alignment vs + the changed-atom term.

Each checkpoint is one variant of ``gentp train transition`` on the same data, representation and
seed (train them with ``--syb-weight 1 --change-weight 0`` (paper), ``--syb-weight 10
--change-weight 0`` and ``--syb-weight 10 --change-weight 10`` (the small preset)). Records, per
variant, the 1-step predicate accuracy, the accuracy on the atoms a step changes and, with
``--eval DIR`` (a ``gentp eval`` folder per variant, same order; ``-`` for none), the share of trials in which a
plan was found and the success rate:
``ablation.transition_loss.<task>.<variant>.{pred_acc_1step,changed_acc_1step,plan_found,success}``.

    python benchmarks/loss_ablation.py --model PAPER --model SYB --model CHANGE [--eval E1 --eval E2 --eval E3]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.results import record  # noqa: E402
from gentp_cli.plan.evaluate import current_trials, read_trials  # noqa: E402
from benchmarks.transition_diag import load_checkpoint  # noqa: E402
from gentp_cli.train.transition import evaluate_trajectories  # noqa: E402


def variant(train: dict) -> str:
    """paper / syb10 / syb10-change10 ... from a checkpoint's training config."""
    syb, chg = float(train.get("syb_weight", 1.0)), float(train.get("change_weight", 0.0))
    if syb == 1.0 and chg == 0.0:
        return "paper"
    return f"syb{syb:g}" + (f"-change{chg:g}" if chg else "")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", type=Path, action="append", required=True)
    ap.add_argument("--eval", type=Path, action="append", default=[])
    ap.add_argument("--objects", default="seen", help="object set of the eval trials counted")
    a = ap.parse_args()
    if a.eval and len(a.eval) != len(a.model):
        sys.exit("give one --eval folder per --model (same order) or none")
    torch.set_num_threads(1)
    for i, ck in enumerate(a.model):
        cfg, model, trajs = load_checkpoint(ck)
        task, name = cfg["task"], variant(cfg["train"])
        m = evaluate_trajectories(model, trajs, np.asarray(cfg["val_trajectories"]), "cpu")
        key, cmd = f"ablation.transition_loss.{task}.{name}", "python benchmarks/loss_ablation.py " + \
            " ".join(f"--model {p}" for p in a.model) + "".join(f" --eval {p}" for p in a.eval) + \
            f" --objects {a.objects}"
        note = f"{cfg['train']['epochs']} epochs, seed {cfg['train']['seed']}, {ck}"
        record(f"{key}.pred_acc_1step", round(m["pred_acc_1step"], 4), "fraction", cmd, note)
        record(f"{key}.changed_acc_1step", round(m["changed_acc_1step"], 4), "fraction", cmd, note)
        line = f"{task} {name}: acc {m['pred_acc_1step']:.4f}, changed atoms {m['changed_acc_1step']:.4f}"
        if a.eval and str(a.eval[i]) != "-":
            trials = [t for t in current_trials(read_trials(a.eval[i] / "trials.jsonl"))
                      if Path(t["model"]).resolve() == ck.resolve() and t["objects"] == a.objects]
            found = sum(t["found"] for t in trials) / max(1, len(trials))
            ok = sum(t["success"] for t in trials) / max(1, len(trials))
            enote = f"{len(trials)} trials ({a.objects}, 60 s search limit), {a.eval[i]}"
            record(f"{key}.plan_found", round(found, 4), "fraction", cmd, enote)
            record(f"{key}.success", round(ok, 4), "fraction", cmd, enote)
            line += f", plan found {found:.2f}, success {ok:.2f} ({len(trials)} trials)"
        print(line)


if __name__ == "__main__":
    main()
