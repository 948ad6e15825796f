"""One transition-training step of Ours, f_seg run on every slot vs on the valid slots only.

A frame has K object slots (16 at every preset) but the kitchen fills about 7; the mask alignment
ran f_seg's deconvolutions on all of them and weighed the padded ones 0. This times the same
batches both ways (forward + backward, median over ``--steps``, the two alternating
so that the machine's noise falls on both) and checks that the loss is the same number.
Records ``train.step.<preset>.ours.{all_slots_s, valid_slots_s, speedup, loss_rel_diff}``.

    python benchmarks/train_step_bench.py --data runs/nov30/data/explore-rearrangement-floor0.5 \\
        --rep runs/nov30/train/rep-hybrid-s0 --preset small --steps 20 --threads 2
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.results import record  # noqa: E402
from gentp_cli.train import transition as T  # noqa: E402
from gentp_cli.train.config import MODEL_PRESETS, TRANSITION_PRESETS  # noqa: E402
from gentp_cli.train.frames import encode_states, load_trajectories, open_checked  # noqa: E402


def all_slots(rep) -> None:
    """Make ``rep.decode_mask`` ignore ``valid``: f_seg on every slot (the step before)."""
    plain = type(rep).decode_mask
    rep.decode_mask = lambda x, valid=None: plain(rep, x)


def valid_slots(rep) -> None:
    """Undo :func:`all_slots`."""
    rep.__dict__.pop("decode_mask", None)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True, help="an exploration dataset (gentp gen-data explore)")
    ap.add_argument("--rep", type=Path, required=True, help="a hybrid representation (gentp train pretrain)")
    ap.add_argument("--preset", default="small", choices=("debug", "small", "paper"))
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    cfg = TRANSITION_PRESETS[a.preset]
    rep, _ = T.build_representation("ours", a.rep, MODEL_PRESETS[a.preset])
    trajs = load_trajectories(open_checked(a.data, "explore"), rep.cfg.input_size, rep.cfg.max_objects)
    windows = trajs.windows(cfg.rollout, np.arange(len(trajs)))
    torch.manual_seed(0)
    model = T.build_model("ours", rep, cfg)
    cache = encode_states(model.encode, trajs.states, "cpu")
    opt = torch.optim.Adam([p for p in model.parameters() if p.requires_grad], lr=cfg.lr)
    rng = np.random.default_rng(0)
    times: dict[str, list[float]] = {"all": [], "valid": []}
    diffs = []
    for i in range(a.steps + 2):
        win = windows[rng.integers(0, len(windows), cfg.batch_size)]
        frames, acts = trajs.window_batch(win, cfg.rollout, "cpu")
        xs = list(cache[torch.from_numpy(trajs.window_states(win, cfg.rollout))].unbind(1))
        losses = {}
        for name in ("all", "valid") if i % 2 else ("valid", "all"):
            (all_slots if name == "all" else valid_slots)(model.rep)
            t0 = time.perf_counter()
            loss = T.rollout_loss(model, frames, acts, cfg, True, xs)
            opt.zero_grad()
            loss["loss"].backward()
            dt = time.perf_counter() - t0
            losses[name] = float(loss["loss"].detach())
            if i >= 2:
                times[name].append(dt)
        valid_slots(model.rep)
        diffs.append(abs(losses["all"] - losses["valid"]) / max(abs(losses["all"]), 1e-12))
        opt.step()
    all_s, valid_s = statistics.median(times["all"]), statistics.median(times["valid"])
    cmd = (f"python benchmarks/train_step_bench.py --data {a.data} --rep {a.rep} --preset {a.preset} "
           f"--steps {a.steps} --threads {a.threads}")
    key = f"train.step.{a.preset}.ours"
    print(f"f_seg on every slot {all_s:.3f} s, on the valid slots {valid_s:.3f} s ({all_s / valid_s:.2f}x); "
          f"largest relative loss difference {max(diffs):.1e}")
    record(f"{key}.all_slots_s", round(all_s, 4), "s", cmd, "median forward + backward of one batch, f_seg on all K slots")
    record(f"{key}.valid_slots_s", round(valid_s, 4), "s", cmd, "the same batches, f_seg on the valid slots only")
    record(f"{key}.speedup", round(all_s / valid_s, 2), "x", cmd)
    record(f"{key}.loss_rel_diff", float(f"{max(diffs):.2e}"), "", cmd, "largest |loss_all - loss_valid| / |loss_all|")


if __name__ == "__main__":
    main()
