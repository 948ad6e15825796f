"""``gentp eval search-time``: the appendix protocol on Rearrangement.

For every plan length k in ``steps``, the goal :data:`~.evaluate.SEARCH_TIME_GOALS` [k] is
searched with max depth k in ``rollouts`` seeded episodes, by each variant:

* ``pruned``    -- Alg. 1 (best pixel per predicted state) in the paper's plain BFS (no merge);
* ``merged``    -- pruned + merging of states already reached;
* ``bounded``   -- merged + branch and bound + every level narrowed to the goal in the steps left
  (gentp's default: the plan of merged, fewer nodes and model calls);
* ``narrowed``  -- bounded with the last level narrowed only, no lookahead (``SearchConfig.lookahead``);
* ``unnarrowed`` -- bounded without narrowing the last level (``SearchConfig.narrow``);
* ``pixelwise`` -- every masked pixel a node, no merge (the appendix's baseline);
* ``beam``      -- bounded, keeping the ``beam`` most confident nodes per level (beyond the paper);
* ``planned``   -- bounded with ``--effects --target-pairs --held-pairs``: the search as the debug and small
  presets evaluate (atoms a (skill, target) hardly ever changed in the exploration data, a skill's relations
  between its target and a name it does not carry, and those between a held name and a name apart from
  the target, keep their values; plan/effects.py, plan/frame.py; before the forty-third session without
  ``--held-pairs``).

Search time includes encoding the observation. A search that hits ``time_limit`` counts as the
limit and marks the variant ``>limit`` for longer plans (they are not run). The 95% interval is
1.96 standard errors (normal approximation).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Iterator

import click

from ..provenance import git_revision, now_iso, write_json
from ..train.checkpoint import model_digest
from .evaluate import SEARCH_TIME_GOALS
from .planner import SearchConfig, load_planner_model, plan_from_frame
from .sampler import SamplerConfig

#: variant -> (sampler, merge, bound, beam?, narrow, lookahead): beam uses SearchTimeConfig.beam nodes per level.
VARIANTS = {"pruned": (SamplerConfig(), False, False, False, False, False),
            "merged": (SamplerConfig(), True, False, False, False, False),
            "bounded": (SamplerConfig(), True, True, False, True, True),
            "unnarrowed": (SamplerConfig(), True, True, False, False, False),
            "narrowed": (SamplerConfig(), True, True, False, True, False),
            "pixelwise": (SamplerConfig(pixelwise=True), False, False, False, False, False),
            "beam": (SamplerConfig(), True, True, True, True, True),
            "planned": (SamplerConfig(effects=True, target_pairs=True, held_pairs=True), True, True, False, True, True)}


@dataclass(frozen=True)
class SearchTimeConfig:
    """`gentp eval search-time`."""

    model: Path
    rollouts: int = 20
    steps: tuple[int, ...] = (1, 2, 3, 4, 5)
    time_limit: float = 1000.0
    variants: tuple[str, ...] = ("pruned", "pixelwise")
    out: Path | None = None
    beam: int = 8


def mean_ci(xs: list[float]) -> tuple[float, float]:
    """Mean and 1.96 standard errors (0 for one sample)."""
    m = sum(xs) / len(xs)
    if len(xs) < 2:
        return m, 0.0
    sd = math.sqrt(sum((x - m) ** 2 for x in xs) / (len(xs) - 1))
    return m, 1.96 * sd / math.sqrt(len(xs))


def rollout_frames(model: Path, rollouts: int):
    """The protocol's set-up: (Rearrangement spec, its names, the loaded model, the first frames of
    the Seen episodes seeded 0 .. rollouts - 1). The model's effects table is read here, at load as its
    preconditions and frame axioms are, so that no search's time includes reading its data."""
    from ..sim.episode import reset_episode
    from ..sim.oracle_bench import make_env
    from ..sim.spec import load_spec
    spec = load_spec("rearrangement")
    names = list(spec.names)
    lm = load_planner_model(model, "rearrangement", len(names))
    lm.effects(names)
    env = make_env("rearrangement", "seen", held_tilt=lm.held_tilt)
    frames = []
    for r in range(rollouts):
        reset_episode(env, r)
        frames.append(env.observe())
    env.close()
    return spec, names, lm, frames


def search_rollouts(spec, names: list[str], lm, frames: list, goal, scfg, search: SearchConfig) -> Iterator[Any]:
    """The search from each rollout's frame (:func:`rollout_frames`; seeded by the rollout's index),
    one :class:`~gentp_cli.plan.search.SearchResult` at a time."""
    for r, frame in enumerate(frames):
        yield plan_from_frame(lm, frame, names, goal, scfg, search, r, n_roles=len(spec.roles))[0]


def run_search_time(cfg: SearchTimeConfig) -> dict[str, Any]:
    """Time the searches; returns {variant: {k: {mean_s, ci95_s, found, timed_out, n, nodes_expanded,
    model_evaluations}}} (the last two: means over the rollouts)."""
    from ..errors import UserError
    from ..symbols import parse_goal
    bad = [v for v in cfg.variants if v not in VARIANTS] + [str(k) for k in cfg.steps if k not in SEARCH_TIME_GOALS]
    if bad:
        raise UserError(f"unknown variant/step {', '.join(bad)}; valid variants: {', '.join(VARIANTS)}; steps 1..5")
    spec, names, lm, frames = rollout_frames(cfg.model, cfg.rollouts)
    out: dict[str, Any] = {}
    for v in cfg.variants:
        scfg, merge, bound, beamed, narrow, ahead = VARIANTS[v]
        search = SearchConfig(0, merge, cfg.time_limit, cfg.beam if beamed else 0, bound, narrow=narrow,
                              lookahead=ahead)
        out[v], over = {}, False
        for k in cfg.steps:
            if over:
                out[v][k] = {"mean_s": None, "ci95_s": None, "over_limit": True}
                continue
            goal = parse_goal(SEARCH_TIME_GOALS[k], names)
            times, found, hit, nodes, calls = [], 0, 0, [], []
            for res in search_rollouts(spec, names, lm, frames, goal, scfg, replace(search, max_depth=k)):
                times.append(min(res.seconds, cfg.time_limit) if not res.timed_out else cfg.time_limit)
                found, hit = found + res.found, hit + res.timed_out
                nodes.append(res.nodes_expanded)
                calls.append(res.evaluations)
                if res.timed_out:
                    over = True
                    break
            m, ci = mean_ci(times)
            out[v][k] = {"mean_s": m, "ci95_s": ci, "found": found, "timed_out": hit, "n": len(times),
                         "over_limit": hit > 0, "nodes_expanded": sum(nodes) / len(nodes),
                         "model_evaluations": sum(calls) / len(calls)}
            click.echo(f"{v} {k} step(s): {m:.3f} +- {ci:.3f} s ({found}/{len(times)} found"
                       f"{', time limit hit' if hit else ''})")
    write_json(Path(cfg.out or "runs/search_time") / "search_time.json",
               {"results": out, "model": str(cfg.model), "model_sha256": model_digest(cfg.model),
                "method": lm.method, "goals": SEARCH_TIME_GOALS, "beam": cfg.beam,
                "rollouts": cfg.rollouts, "time_limit": cfg.time_limit, "revision": git_revision(),
                "written_at": now_iso()})
    return out
