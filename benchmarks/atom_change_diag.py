"""Which steps a transition model predicts to turn one atom on, beside the truth and the real frame's reading.

For every step of the first ``--per-layout`` trajectories of each layout of a checkpoint's
exploration data (every ``--every``-th of them) in which the
atom (say ``Cooked(food)``) is false before, grouped by (skill, target, whether the atom's first
object is held before, whether the step succeeded): how many steps, in how many the atom is true
after (ground truth), and in how many it reads p > 0.5 one step ahead of the real latent (1-step),
along the trajectory's rollout from its first frame (rollout), and in the frozen representation's
decoding of the real next frame (real). A group whose 1-step and real columns are high while the
truth is 0 is a step the model learned to "change" because the representation misreads its result
(L_reg pulls the prediction toward that misread latent); the search finds exactly such steps.

    python benchmarks/atom_change_diag.py runs/reproduce-small/train/cooking-ours-s0 --atom "Cooked(food)" --per-layout 20
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from gentp_cli.data.schema import SKILLS  # noqa: E402
from gentp_cli.plan.planner import load_planner_model  # noqa: E402
from gentp_cli.plan.symbolic import atom_keys, flatten  # noqa: E402
from gentp_cli.sim.spec import load_spec  # noqa: E402
from gentp_cli.symbols import UNARY, parse_goal  # noqa: E402
from gentp_cli.train.frames import load_trajectories, open_checked  # noqa: E402
from gentp_cli.train.transition import _param  # noqa: E402


@torch.no_grad()
def step_rows(model, trajs, every: int, n: int, atom: int, first: int) -> list[tuple[tuple, np.ndarray]]:
    """(group key, [true after, 1-step, rollout, real] as 0/1) for every step with atom ``atom``
    (index in :func:`~gentp_cli.plan.symbolic.flatten` order over ``n`` names; ``first``: its first
    object's slot) false before."""
    def atom_value(unary: torch.Tensor, binary: torch.Tensor) -> float:
        return float(flatten(unary, binary, n)[0, atom])

    rows = []
    held = UNARY.index("InHand")
    for i in range(0, len(trajs.length), every):
        T = int(trajs.length[i])
        frames, acts = trajs.window_batch(np.asarray([[i, 0]]), T, "cpu")
        xs = [model.encode(f) for f in frames]
        x_roll = xs[0]
        for t in range(T):
            args = (acts["skill"][:, t], acts["target"][:, t], _param(model, acts, t), frames[t]["valid"])
            one = model.decode_symbols(model.transition(xs[t], *args))
            x_roll = model.transition(x_roll, *args)
            if atom_value(frames[t]["unary"], frames[t]["binary"]) != 0:
                continue
            key = (SKILLS[int(acts["skill"][0, t])], int(acts["target"][0, t]),
                   bool(frames[t]["unary"][0, first, held] == 1), bool(acts["success"][0, t]))
            vals = [atom_value(frames[t + 1]["unary"], frames[t + 1]["binary"]) == 1,
                    *(atom_value(*u) > 0 for u in
                      (one, model.decode_symbols(x_roll), model.decode_symbols(xs[t + 1])))]
            rows.append((key, np.asarray(vals, np.int64)))
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("model", type=Path, help="a transition checkpoint (gentp train transition)")
    ap.add_argument("--atom", required=True, help='one atom over the task\'s names, e.g. "Cooked(food)"')
    ap.add_argument("--per-layout", type=int, default=20, help="read the first N trajectories of each layout (0: all)")
    ap.add_argument("--every", type=int, default=1, help="of those, use every N-th trajectory")
    a = ap.parse_args()
    torch.set_num_threads(2)
    cfg = json.loads((a.model / "config.json").read_text())
    names = list(load_spec(cfg["task"]).names)
    lits = parse_goal(a.atom, names).literals
    if len(lits) != 1 or not lits[0].positive:
        ap.error(f"--atom takes one positive atom over {', '.join(names)}, got {a.atom!r}")
    lit = lits[0]
    model = load_planner_model(a.model, cfg["task"], len(names)).model
    rc = model.rep.cfg
    trajs = load_trajectories(open_checked(Path(cfg["data"]["root"]), "explore"), rc.input_size, rc.max_objects,
                              a.per_layout)
    groups: dict[tuple, np.ndarray] = defaultdict(lambda: np.zeros(5, np.int64))
    atom = atom_keys(names).index(lit.key())
    for key, vals in step_rows(model, trajs, a.every, len(names), atom, names.index(lit.args[0])):
        groups[key] += np.concatenate([[1], vals])
    print(f"{a.atom} false before; steps grouped by skill, target, {lit.args[0]} held, success")
    print(f"{'skill':6s} {'target':8s} {'held':5s} {'ok':5s} {'steps':>6s} {'true':>5s} {'1-step':>7s} "
          f"{'rollout':>8s} {'real':>5s}")
    for (skill, target, held, ok), v in sorted(groups.items()):
        print(f"{skill:6s} {names[target]:8s} {str(held):5s} {str(ok):5s} {v[0]:6d} {v[1]:5d} {v[2]:7d} {v[3]:8d} {v[4]:5d}")
    tot = sum(groups.values())
    print(f"all: {tot[0]} steps, true after {tot[1]}, 1-step {tot[2]}, rollout {tot[3]}, real frame {tot[4]}")


if __name__ == "__main__":
    main()
