"""Along the plan the default search returns: the goal atoms' probability predicted vs read off the real frame.

For each episode: plan the task's goal with gentp's default search, then execute the plan step by
step; after each step print p(atom) for every goal atom twice -- as the transition model predicted
it for that node, and as the frozen representation decodes the real observation after the step.
A predicted goal atom far above the real reading is a transition-model hallucination the search
exploits (not a perception error); nothing is recorded.

    python benchmarks/goal_atoms_diag.py --model runs/exp200/train/cooking-ours-s0 --task cooking --episodes 4
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from gentp_cli.plan.execute import execute_steps  # noqa: E402
from gentp_cli.sim.episode import reset_episode  # noqa: E402
from gentp_cli.plan.observe import frame_batch  # noqa: E402
from gentp_cli.plan.planner import SearchConfig, load_planner_model, plan_from_frame, step_rows  # noqa: E402
from gentp_cli.plan.sampler_config import SamplerConfig  # noqa: E402
from gentp_cli.plan.symbolic import GoalMask, atom_keys, flatten  # noqa: E402
from gentp_cli.sim.oracle_bench import make_env  # noqa: E402
from gentp_cli.sim.spec import load_spec  # noqa: E402
from gentp_cli.symbols import parse_goal  # noqa: E402


@torch.no_grad()
def real_probs(lm, frame, names: list[str], index: list[int]) -> list[float]:
    """p of the atoms ``index`` decoded from the real observation ``frame``."""
    rc = lm.model.rep.cfg
    x = lm.model.encode(frame_batch(frame, names, rc.input_size, rc.max_objects))
    p = torch.sigmoid(flatten(*lm.model.decode_symbols(x), len(names)))[0]
    return [round(float(p[i]), 3) for i in index]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", type=Path, required=True)
    ap.add_argument("--task", default="cooking")
    ap.add_argument("--objects", default="seen")
    ap.add_argument("--episodes", type=int, default=4)
    args = ap.parse_args()
    spec = load_spec(args.task)
    names = list(spec.names)
    goal = parse_goal(spec.goal, names)
    lm = load_planner_model(args.model, args.task, len(names))
    keys = atom_keys(names)
    index = [int(i) for i in GoalMask.build(goal, names).index]
    print("goal atoms:", [keys[i] for i in index])
    env = make_env(args.task, args.objects)
    for ep in range(args.episodes):
        reset_episode(env, ep)
        frame = env.observe()
        res, info = plan_from_frame(lm, frame, names, goal, SamplerConfig(), SearchConfig(spec.max_plan_depth, True, 60.0),
                                    ep, n_roles=len(spec.roles))
        sampler = info["sampler"]
        rows = step_rows(res, names, frame, lm.model.param_kind)
        print(f"episode {ep}: {'plan' if res.found else 'no plan'}")
        for cand, row in zip(res.plan, rows):
            with torch.no_grad():
                p = torch.sigmoid(sampler.node_logits(cand.state))[0]
            out = execute_steps(env, [row], goal)["steps"][0]
            print(f"  {row['skill']} {row['target']:<8} predicted {[round(float(p[i]), 3) for i in index]}  "
                  f"real {real_probs(lm, env.observe(), names, index)}  ({out['reason']})")
    env.close()


if __name__ == "__main__":
    main()
