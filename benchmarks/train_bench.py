"""Training benchmark: data (made if missing), pretraining, then every method on one task.

Records ``train.<preset>.pretrain.{pred_acc_seen,pred_acc_unseen,mask_iou_seen,mask_iou_unseen,wall_s}``
and ``train.<preset>.transition.<method>.<task>.{pred_acc_1step,pred_acc_multistep,wall_s}`` with
:func:`results.record`. ``--preset small`` is the CPU-hour run of the issue; ``--preset debug``
checks the script in a few minutes. pred_acc is the mean over predicates of each predicate's
accuracy over all labelled atoms (most atoms are false, so F1 is in the run folders' metrics.json).

    python benchmarks/train_bench.py --preset debug --task cooking [--skip-transition]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
import json  # noqa: E402

from benchmarks.results import record  # noqa: E402
from gentp_cli.paths import REPO_ROOT  # noqa: E402

PY = sys.executable
METHODS = ("ours", "ours-no-pre", "ours-no-seg", "daf", "daf-no-pre")


def sh(args: list[str]) -> float:
    """Run a gentp command (through python -m), return its wall time; exit on failure."""
    t0 = time.perf_counter()
    print("+", " ".join(args), flush=True)
    proc = subprocess.run([PY, "-m", *args], cwd=REPO_ROOT)
    if proc.returncode:
        sys.exit(f"failed ({proc.returncode}): {' '.join(args)}")
    return time.perf_counter() - t0


def data(kind: str, out: Path, preset: str, extra: list[str]) -> None:
    if not (out / "manifest.json").is_file():
        sh(["gentp_cli.cli_data", "gen-data", kind, "--preset", preset, "--out", str(out), "--no-preview",
            *extra, *(["--resume"] if out.exists() else [])])


def best(out: Path) -> dict:
    return json.loads((out / "metrics.json").read_text())["best"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="small", choices=("debug", "small", "paper"))
    ap.add_argument("--task", default="cooking")
    ap.add_argument("--root", type=Path, default=REPO_ROOT / "runs" / "train-bench")
    ap.add_argument("--unseen-frames", type=int, default=None, help="Unseen validation frames (default: preset val)")
    ap.add_argument("--skip-transition", action="store_true")
    ap.add_argument("--methods", default=",".join(METHODS))
    ap.add_argument("--threads", type=int, default=0, help="torch CPU threads per run (0: all cores)")
    a = ap.parse_args()
    root = a.root / a.preset
    seen, unseen, explore = root / "data-pretrain", root / "data-unseen", root / f"data-explore-{a.task}"
    data("pretrain", seen, a.preset, [])
    data("pretrain", unseen, a.preset, ["--objects", "unseen1", "--train-frames", "0"]
         + (["--val-frames", str(a.unseen_frames)] if a.unseen_frames else []))
    p = a.preset
    reps = {}
    for name, extra in (("hybrid", []), ("no-seg", ["--no-seg"])):
        out = root / f"rep-{name}"
        reps[name] = out
        if (out / "metrics.json").is_file():      # finished earlier: keep its recorded figures
            continue
        cmd = ["gentp_cli.cli_train", "train", "pretrain", "--preset", p, "--data", str(seen), "--unseen", str(unseen),
               "--out", str(out), *extra, *(["--resume"] if (out / "last").exists() else [])]
        wall = sh(cmd)
        m = best(out)
        tag = "pretrain" if name == "hybrid" else "pretrain_noseg"
        command = "python " + " ".join(["-m"] + cmd)
        for key, val in (("pred_acc_seen", m["seen/acc"]), ("pred_acc_unseen", m.get("unseen/acc")),
                         ("mask_iou_seen", m.get("seen/mask_iou")), ("mask_iou_unseen", m.get("unseen/mask_iou")),
                         ("pred_f1_seen", m["seen/f1"]), ("pred_f1_unseen", m.get("unseen/f1"))):
            if val is not None and val == val:
                record(f"train.{p}.{tag}.{key}", round(float(val), 4), "fraction", command)
        record(f"train.{p}.{tag}.wall_s", round(wall, 1), "s", command)
    if a.skip_transition:
        return
    data("explore", explore, a.preset, ["--task", a.task])
    for method in a.methods.split(","):
        rep = {"ours": reps["hybrid"], "daf": reps["hybrid"], "ours-no-seg": reps["no-seg"]}.get(method)
        out = root / f"trans-{method}-{a.task}"
        cmd = ["gentp_cli.cli_train", "train", "transition", "--preset", p, "--data", str(explore), "--method", method,
               "--out", str(out), *(["--rep", str(rep)] if rep else []),
               *(["--threads", str(a.threads)] if a.threads else [])]
        wall = None
        if not (out / "metrics.json").is_file():   # finished earlier: keep its recorded wall time
            wall = sh(cmd + (["--resume"] if (out / "last").exists() else []))
        m = best(out)
        command = "python " + " ".join(["-m"] + cmd)
        for key, name in (("pred_acc_1step", "pred_acc_1step"), ("pred_acc_multistep", "pred_acc_multistep"),
                          ("1step/f1", "pred_f1_1step"), ("multistep/f1", "pred_f1_multistep")):
            record(f"train.{p}.transition.{method}.{a.task}.{name}", round(float(m[key]), 4), "fraction", command)
        if wall is not None:
            record(f"train.{p}.transition.{method}.{a.task}.wall_s", round(wall, 1), "s", command)

if __name__ == "__main__":
    main()
