"""Time gentp's default search (variant ``bounded``: merge + bound + narrowing + lookahead) on the
search-time goal of K steps over Seen rollouts 0 .. R-1, and check a code change keeps its plans.

Each round runs every rollout once; the figure is the median over rounds of the mean search time.
``--out FILE`` writes the times and each rollout's plan signature (found, (skill, target, pixel) per
step, confidence to 5 places, nodes expanded); ``--compare FILE`` checks the plans against such a
file (written by another revision: ``git stash``, run, ``git stash pop``, run with ``--compare``).
``--profile`` prints the 25 most expensive functions of one more round (cProfile, by own time).

    python benchmarks/search_ab.py CKPT [--steps 5] [--rollouts 5] [--rounds 3] [--threads 2]
                                   [--out FILE] [--compare FILE] [--profile] [--presets-sampler]
"""

from __future__ import annotations

import argparse
import cProfile
import json
import pstats
import statistics
from pathlib import Path

import torch

from gentp_cli.plan.evaluate import SEARCH_TIME_GOALS
from gentp_cli.plan.planner import SearchConfig
from gentp_cli.plan.sampler import SamplerConfig
from gentp_cli.plan.search_time import VARIANTS, rollout_frames, search_rollouts
from gentp_cli.symbols import parse_goal


def signature(res) -> list:
    """A search result -> what must not change: found, the plan's steps, its confidence, the nodes."""
    return [bool(res.found), [[c.skill, int(c.target), list(c.param)] for c in res.plan],
            round(float(res.confidence), 5), int(res.nodes_expanded)]


def one_round(spec, names, lm, frames, goal, k: int, scfg: SamplerConfig) -> tuple[list[float], list[list]]:
    """Search every rollout once -> (seconds, signatures)."""
    times, sigs = [], []
    for res in search_rollouts(spec, names, lm, frames, goal, scfg, SearchConfig(k, True, 120.0)):
        times.append(res.seconds)
        sigs.append(signature(res))
    return times, sigs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("model", type=Path)
    ap.add_argument("--steps", type=int, default=5)
    ap.add_argument("--rollouts", type=int, default=5)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", type=Path)
    ap.add_argument("--compare", type=Path)
    ap.add_argument("--profile", action="store_true")
    ap.add_argument("--presets-sampler", action="store_true",
                    help="plan with --effects --target-pairs --held-pairs, as the debug and small presets evaluate")
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    spec, names, lm, frames = rollout_frames(a.model, a.rollouts)
    goal = parse_goal(SEARCH_TIME_GOALS[a.steps], names)
    scfg = VARIANTS["planned"][0] if a.presets_sampler else SamplerConfig()
    one_round(spec, names, lm, frames, goal, a.steps, scfg)                        # warm-up
    means, sigs = [], None
    for _ in range(a.rounds):
        times, sigs = one_round(spec, names, lm, frames, goal, a.steps, scfg)
        means.append(statistics.mean(times))
        print(f"round: mean {means[-1]:.3f} s, per rollout {[round(t, 2) for t in times]}", flush=True)
    print(f"{a.steps} steps, {a.rollouts} rollouts, {a.threads} threads: median of round means "
          f"{statistics.median(means):.3f} s; found {sum(s[0] for s in sigs)}/{len(sigs)}; "
          f"nodes {[s[3] for s in sigs]}")
    if a.out:
        a.out.write_text(json.dumps({"means": means, "signatures": sigs}, indent=1))
    if a.compare:
        old = json.loads(a.compare.read_text())["signatures"]
        diff = [i for i, (x, y) in enumerate(zip(old, sigs)) if x != y]
        print("same plans as", a.compare, ":", not diff and len(old) == len(sigs), diff or "")
    if a.profile:
        prof = cProfile.Profile()
        prof.enable()
        one_round(spec, names, lm, frames, goal, a.steps, scfg)
        prof.disable()
        pstats.Stats(prof).sort_stats("tottime").print_stats(25)


if __name__ == "__main__":
    main()
