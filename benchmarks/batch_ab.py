"""A/B of expanding a search level in batches of nodes (``SearchConfig.batch``) on the search-time
goal of K steps, 5 Seen rollouts, alternating rounds; checks that every setting returns the same plans.

    python benchmarks/batch_ab.py CKPT K [BATCH ...]      (default batches: 1 16)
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
    k = int(sys.argv[2])
    batches = [int(b) for b in sys.argv[3:]] or [1, 16]
    spec, names, lm, frames = rollout_frames(Path(sys.argv[1]), 5)
    goal = parse_goal(SEARCH_TIME_GOALS[k], names)
    plans: dict[int, list] = {}
    for _ in range(2):
        for b in batches:
            times, nodes, got = [], [], []
            for res in search_rollouts(spec, names, lm, frames, goal, SamplerConfig(),
                                       SearchConfig(k, True, 60.0, 0, True, b)):
                times.append(res.seconds)
                nodes.append(res.nodes_expanded)
                got.append((res.found, [(c.skill, c.target, c.param) for c in res.plan], round(res.confidence, 4)))
            plans.setdefault(b, got)
            print(f"batch {b}: median {statistics.median(times):.3f} s, found {sum(g[0] for g in got)}/5, "
                  f"nodes {nodes}, {sum(times) / max(1, sum(nodes)) * 1000:.1f} ms per node", flush=True)
    same = all(p == plans[batches[0]] for p in plans.values())
    print("same plans in every setting:", same)


if __name__ == "__main__":
    main()
