"""Where along the task's oracle plan a transition model's predictions go wrong, imagined and real.

For each episode the task spec's oracle plan (``oracle = [...]``) is executed in the simulator
with oracle pixels. Before every step the model expands (Alg. 1, the planner's default sampler)
two states: the one it imagined by following the oracle plan from the start (open loop: what the
search sees), and the encoding of the real frame (one step from reality). Among the candidates of
the oracle's (skill, target) the one nearest the true next state (fewest wrong atoms) is kept, and
its wrong atoms are printed; the imagined chain continues from that candidate. ``wrong`` 0 at
every step means the search can find the oracle plan; the first step where the imagined chain
errs and the real one does not is where multi-step drift starts. ``--plan`` follows another plan
(``gentp data inspect --plan`` syntax) with oracle pixels instead. Prints only (no results.json).

    python benchmarks/oracle_path_diag.py --model runs/exp200/train/rearrangement-ts-ours-s0 --task rearrangement
    python benchmarks/oracle_path_diag.py --model MODEL --task cooking --plan "pick food, place pan, pick food, place bowl"
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from gentp_cli.data.plan_coverage import parse_plan  # noqa: E402
from gentp_cli.plan.planner import encode_root, load_planner_model  # noqa: E402
from gentp_cli.plan.sampler import SamplerConfig  # noqa: E402
from gentp_cli.plan.symbolic import atom_keys  # noqa: E402
from gentp_cli.sim.oracle import oracle_pixel  # noqa: E402
from gentp_cli.sim.oracle_bench import make_env  # noqa: E402
from gentp_cli.sim.skills import execute  # noqa: E402
from gentp_cli.sim.spec import load_spec  # noqa: E402
from gentp_cli.symbols import evaluate  # noqa: E402


def true_vector(env, names) -> np.ndarray:
    """(A,) bool: the env's true atoms in the planner's flattened order."""
    truth = evaluate(env.symbolic_state(), names)
    return np.array([truth[k] for k in atom_keys(names)], dtype=bool)


def nearest(cands, skill: str, target: int, truth: np.ndarray):
    """The candidate of (skill, target) with the fewest atoms differing from ``truth`` (None if none)."""
    mine = [c for c in cands if c.skill == skill and c.target == target]
    return min(mine, key=lambda c: int(np.sum(np.asarray(c.symbols) != truth)), default=None)


def describe(c, truth: np.ndarray, keys: list[str]) -> str:
    """'wrong k: +atom -atom ...' for a candidate (+ predicted but false, - true but missed)."""
    if c is None:
        return "not evaluated (skipped by the preconditions, or no cell)"
    pred = np.asarray(c.symbols)
    diff = [("+" if pred[i] else "-") + keys[i] for i in np.flatnonzero(pred != truth)]
    return f"wrong {len(diff)}: {' '.join(diff) or '-'} (conf {c.confidence:.3f})"


@torch.no_grad()
def run_episode(lm, task: str, objects: str, seed: int, plan: list[tuple[str, str]] | None = None,
                scfg: SamplerConfig | None = None) -> None:
    spec = load_spec(task)
    names, n_roles = list(spec.names), len(spec.roles)
    keys = atom_keys(names)
    env = make_env(task, objects, None)
    env.reset(seed=seed)
    imagined, sampler = None, None
    print(f"== episode {seed} ({objects})")
    for skill, target in plan or [(st.skill, st.target) for st in spec.oracle]:
        frame = env.observe()
        x_real, _, _, real_sampler = encode_root(lm, frame, names, scfg or SamplerConfig(), seed, n_roles)
        if imagined is None:
            imagined, sampler = x_real, real_sampler
        pixel = oracle_pixel(env, frame, skill, target)
        r = execute(env, frame, skill, pixel)
        truth = true_vector(env, names)
        t = names.index(target)
        from_real = nearest(real_sampler.expand(x_real), skill, t, truth)
        from_imagined = nearest(sampler.expand(imagined), skill, t, truth)
        print(f"{skill} {target}: executed {r.reason}")
        print(f"   imagined: {describe(from_imagined, truth, keys)}")
        print(f"   real:     {describe(from_real, truth, keys)}")
        if from_imagined is None:
            break
        imagined = from_imagined.state
    env.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", type=Path, required=True)
    ap.add_argument("--task", required=True)
    ap.add_argument("--objects", default="seen")
    ap.add_argument("--episodes", type=int, default=2)
    ap.add_argument("--plan", default=None, help="steps to follow instead of the oracle's, e.g. 'pick food, place pan'")
    ap.add_argument("--target-frame", action="store_true", help="expand with the target frame (gentp plan --target-frame)")
    a = ap.parse_args()
    torch.set_num_threads(1)
    names = list(load_spec(a.task).names)
    plan = parse_plan(a.plan, names) if a.plan else None
    lm = load_planner_model(a.model, a.task, len(names))
    for ep in range(a.episodes):
        run_episode(lm, a.task, a.objects, ep, plan, SamplerConfig(target_frame=a.target_frame))


if __name__ == "__main__":
    main()
