"""Would a second checkpoint accept the plans a first one found? (a verifier for model exploits)

For every recorded eval trial of ``--of`` (a model folder name in the trials' ``model`` field) that
found a non-empty plan, the trial's episode is reset and ``--checker`` (another transition checkpoint)
follows the plan's skeleton -- its (skill, target) sequence, with the checker's own candidates
(Alg. 1, the trial's sampler settings) -- from its encoding of the first frame. The plan is
"verified" when some chain of candidates ends in a state that satisfies the task's goal. Tabulates
verified/rejected against the trial's real success. Prints only (no results.json).

    python benchmarks/cross_check_diag.py runs/reproduce-small/eval/rearrangement \\
        --of rearrangement-ours-s0 --checker runs/sel21/rearrangement-ours-s0-ep8
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from gentp_cli.plan.planner import encode_root, load_planner_model  # noqa: E402
from gentp_cli.sim.episode import reset_episode  # noqa: E402
from gentp_cli.plan.sampler import SamplerConfig  # noqa: E402
from gentp_cli.plan.symbolic import GoalMask  # noqa: E402
from gentp_cli.sim.oracle_bench import make_env  # noqa: E402
from gentp_cli.sim.spec import load_spec  # noqa: E402
from gentp_cli.symbols import parse_goal  # noqa: E402


@torch.no_grad()
def follows_to_goal(lm, frame, plan: list[dict], names: list[str], n_roles: int, scfg: SamplerConfig,
                    goal: GoalMask, seed: int) -> float:
    """The best accumulated confidence of a candidate chain along the plan's skeleton that ends in
    the goal (0 when none does)."""
    x, _, _, sampler = encode_root(lm, frame, names, scfg, seed, n_roles)
    level, last = [(x, 1.0)], []
    for step in plan:
        t = names.index(step["target"])
        last = [(c.state, conf * c.confidence, c.symbols)
                for (_, conf), cands in zip(level, sampler.expand_many([s for s, _ in level]))
                for c in cands if c.skill == step["skill"] and c.target == t]
        if not last:
            return 0.0
        level = [(s, conf) for s, conf, _ in last]
    return max((conf for _, conf, sym in last if goal(sym)), default=0.0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("eval_dir", type=Path, help="an eval folder (holds trials.jsonl)")
    ap.add_argument("--of", required=True, help="the trials' model folder name (end of their 'model' field)")
    ap.add_argument("--checker", type=Path, required=True, help="the transition checkpoint that verifies")
    args = ap.parse_args()
    from gentp_cli.plan.evaluate import read_trials
    trials = read_trials(args.eval_dir / "trials.jsonl")
    trials = [t for t in trials if t["model"].rstrip("/").endswith(args.of) and t["found"] and t["plan"]]
    if not trials:
        ap.error(f"no trial of {args.of!r} with a found plan in {args.eval_dir}")
    task = trials[0]["task"]
    spec = load_spec(task)
    names, n_roles = list(spec.names), len(spec.roles)
    goal = GoalMask.build(parse_goal(spec.goal, names), names)
    lm = load_planner_model(args.checker, task, len(names))
    envs: dict[str, object] = {}
    table = Counter()
    for t in trials:
        env = envs.setdefault(t["objects"], make_env(task, t["objects"]))
        reset_episode(env, t["episode"])
        conf = follows_to_goal(lm, env.observe(), t["plan"], names, n_roles, SamplerConfig(**t["sampler"]), goal,
                               t["episode"])
        table[("success" if t["success"] else "failure", "verified" if conf > 0 else "rejected")] += 1
        print(f"{t['objects']} {t['episode']}: {'success' if t['success'] else 'failure'}, "
              f"{'verified' if conf > 0 else 'rejected'} ({conf:.3f}) "
              f"{[(p['skill'], p['target']) for p in t['plan']]}", flush=True)
    print({f"{a}/{b}": v for (a, b), v in sorted(table.items())})


if __name__ == "__main__":
    main()
