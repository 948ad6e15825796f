"""A/B of the symbol decoding in the search: every n x n pair (the previous code, fixture atoms
overwritten afterwards) vs only the names and pairs with a free atom (gentp now), on the search-time
goal of K steps, 5 Seen rollouts, two alternating rounds.

    python benchmarks/decode_ab.py CKPT K
"""

from __future__ import annotations

import statistics
import sys
from pathlib import Path

from gentp_cli.plan import sampler
from gentp_cli.plan.evaluate import SEARCH_TIME_GOALS
from gentp_cli.plan.planner import SearchConfig
from gentp_cli.plan.sampler import SamplerConfig
from gentp_cli.plan.search_time import rollout_frames, search_rollouts
from gentp_cli.plan.symbolic import flatten
from gentp_cli.symbols import parse_goal


def all_pairs_logits(self, x_next):
    """The previous ``_Base.logits``: decode every pair, then hold the static atoms."""
    logits = flatten(*self.model.decode_symbols(x_next), self.n)
    if self.static is not None:
        cols, root = self.static
        logits[:, cols] = root[cols]
    return logits


def main() -> None:
    k = int(sys.argv[2])
    spec, names, lm, frames = rollout_frames(Path(sys.argv[1]), 5)
    goal = parse_goal(SEARCH_TIME_GOALS[k], names)
    free_slots = sampler._Base.logits
    for _ in range(2):
        for label, fn in (("all pairs", all_pairs_logits), ("free slots", free_slots)):
            sampler.GroundedSampler.logits = fn
            times, nodes = [], []
            for res in search_rollouts(spec, names, lm, frames, goal, SamplerConfig(),
                                       SearchConfig(k, True, 60.0, 0, True)):
                times.append(res.seconds)
                nodes.append(res.nodes_expanded)
            print(f"{label}: median {statistics.median(times):.3f} s, nodes {nodes}, "
                  f"{sum(times) / sum(nodes) * 1000:.1f} ms per node", flush=True)


if __name__ == "__main__":
    main()
