"""A/B of the search's lookahead (``SearchConfig.lookahead``; the last level narrowed in both) on the
search-time goals, Seen rollouts 0 .. R-1: time, nodes, model evaluations, and whether every rollout
returns the same plan (skill, target, pixel, confidence) with and without it.

    python benchmarks/narrow_ab.py CKPT [ROLLOUTS] [STEPS]      (default 10 rollouts, steps 3,4,5)
"""

from __future__ import annotations

import statistics
import sys
from pathlib import Path

from gentp_cli.plan.evaluate import SEARCH_TIME_GOALS
from gentp_cli.plan.planner import SearchConfig
from gentp_cli.plan.sampler import SamplerConfig
from gentp_cli.plan.search_time import rollout_frames, search_rollouts
from gentp_cli.symbols import parse_goal


def main() -> None:
    rollouts = int(sys.argv[2]) if len(sys.argv) > 2 else 10
    steps = [int(k) for k in (sys.argv[3] if len(sys.argv) > 3 else "3,4,5").split(",")]
    spec, names, lm, frames = rollout_frames(Path(sys.argv[1]), rollouts)
    for k in steps:
        goal = parse_goal(SEARCH_TIME_GOALS[k], names)
        plans = {}
        for ahead in (False, True):
            res = list(search_rollouts(spec, names, lm, frames, goal, SamplerConfig(),
                                       SearchConfig(k, True, 60.0, lookahead=ahead)))
            plans[ahead] = [(r.found, [(c.skill, c.target, c.param) for c in r.plan], round(r.confidence, 5))
                            for r in res]
            mean_s = statistics.mean(r.seconds for r in res)
            print(f"{k} steps, lookahead {'on ' if ahead else 'off'}: mean {mean_s:.3f} s, "
                  f"nodes {statistics.mean(r.nodes_expanded for r in res):.0f}, model evaluations "
                  f"{statistics.mean(r.evaluations for r in res):.0f}, found {sum(r.found for r in res)}/{len(res)}",
                  flush=True)
        diff = [i for i, (a, b) in enumerate(zip(plans[False], plans[True])) if a != b]
        print(f"{k} steps: same plans in every rollout: {not diff}" + (f" (differ: {diff})" if diff else ""))


if __name__ == "__main__":
    main()
