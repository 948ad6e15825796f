"""Branch and bound vs the plain merged search on goals given on the command line (max depth 4,
5 Seen Rearrangement rollouts): the same plans, and how many nodes the bound skips.

    python benchmarks/bound_check.py CKPT "OnTop(B, sink)" ...
"""

from __future__ import annotations

import sys
from pathlib import Path

from gentp_cli.plan.planner import SearchConfig
from gentp_cli.plan.sampler import SamplerConfig
from gentp_cli.plan.search_time import rollout_frames, search_rollouts
from gentp_cli.symbols import parse_goal


def main() -> None:
    spec, names, lm, frames = rollout_frames(Path(sys.argv[1]), 5)
    for text in sys.argv[2:]:
        goal = parse_goal(text, names)
        for bound in (False, True):
            rows = []
            for res in search_rollouts(spec, names, lm, frames, goal, SamplerConfig(),
                                       SearchConfig(4, True, 30.0, 0, bound)):
                rows.append((round(res.seconds, 2), res.found, res.nodes_expanded, res.bounded, len(res.plan),
                             round(res.confidence, 3)))
            print(text, "bound" if bound else "no bound", "(s, found, expanded, skipped, steps, confidence):", rows,
                  flush=True)


if __name__ == "__main__":
    main()
