"""How models read the start state of eval episodes: the decoded root atoms against the simulator's.

For each episode seed the task's scene is reset as ``gentp eval`` resets it (:func:`reset_episode`), the first frame is
encoded by each model as the planner encodes its root (:func:`~gentp_cli.plan.planner.encode_root`,
the default sampler), and the atoms the root predicts wrongly are printed (``+`` predicted but false,
``-`` true but missed), with a count per wrong atom at the end. A wrong ``InHand`` at the root leaves
only "place" to the search (the learned preconditions), so no plan is found; this is how the
forty-seventh session traced Rearrangement seed 1's collapse to its representation. Prints only.

    python benchmarks/root_decode_diag.py --task rearrangement --episodes 30 \\
        --model runs/reproduce-small/train/rearrangement-ours-s0 --model runs/reproduce-small/train/rearrangement-ours-s1
"""

from __future__ import annotations

import argparse
import collections
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from gentp_cli.plan.planner import encode_root, load_planner_model  # noqa: E402
from gentp_cli.plan.sampler import SamplerConfig  # noqa: E402
from gentp_cli.plan.symbolic import atom_keys  # noqa: E402
from gentp_cli.sim.episode import reset_episode  # noqa: E402
from gentp_cli.sim.oracle_bench import make_env  # noqa: E402
from gentp_cli.sim.spec import load_spec  # noqa: E402
from gentp_cli.symbols import evaluate  # noqa: E402


def wrong_atoms(pred: np.ndarray, truth: np.ndarray, keys: list[str]) -> list[str]:
    """'+atom' for each atom predicted but false, '-atom' for each true but missed."""
    return [("+" if pred[i] else "-") + keys[i] for i in np.flatnonzero(pred != truth)]


@torch.no_grad()
def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", type=Path, action="append", required=True, help="repeat for several models")
    ap.add_argument("--task", required=True)
    ap.add_argument("--objects", default="seen")
    ap.add_argument("--episodes", type=int, default=30)
    a = ap.parse_args()
    torch.set_num_threads(1)
    spec = load_spec(a.task)
    names = list(spec.names)
    keys = atom_keys(names)
    models = {m: load_planner_model(m, a.task, len(names)) for m in a.model}
    counts = {m: collections.Counter() for m in a.model}
    env = make_env(a.task, a.objects, None)
    for ep in range(a.episodes):
        reset_episode(env, ep)
        frame = env.observe()
        state = evaluate(env.symbolic_state(), names)
        truth = np.array([state[k] for k in keys], dtype=bool)
        for m, lm in models.items():
            _, root, conf, _ = encode_root(lm, frame, names, SamplerConfig(), ep, len(spec.roles))
            wrong = wrong_atoms(np.asarray(root[0]).astype(bool), truth, keys)
            counts[m].update(wrong or ["(exact)"])
            print(f"{ep} {m.name}: conf {float(conf[0]):.3f} wrong {len(wrong)}: {' '.join(wrong) or '-'}")
    env.close()
    for m, c in counts.items():
        print(f"{m.name} over {a.episodes} episodes: " + ", ".join(f"{k} {v}" for k, v in c.most_common()))


if __name__ == "__main__":
    main()
