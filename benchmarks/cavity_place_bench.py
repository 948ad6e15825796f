"""Places on the floor of a covered cavity (the microwave's): where the released object ends.

A place into the microwave enters from the side (sim/clearance.py). Two parts of that entry are
measured against the way they were before session 33:

* ``before``: the fingers along the entry direction (``SIDE_YAW`` 0), and a place whose entry
  stops on contact gives up ("blocked");
* ``yaw``: the fingers across the entry direction (``SIDE_YAW`` pi/2), stopped entries still give up;
* ``after``: the fingers across it, and a stopped entry with the held object already inside the
  cavity lets go there (``skills.stopped_inside``).

For every episode and held role, the same ``--pixels`` pixels of the cavity floor (data/explore.py
``floor_pixels``, drawn with the episode as the seed) are tried in each variant from the same reset:
pick the held role at the middle of its mask, place at the pixel. Counts the outcomes: ``inside``
(Inside(held, target)), ``on`` (OnTop only), ``counter`` (anything else with the place "ok": off the
cavity, e.g. dragged out), ``blocked`` and ``unreachable``.

    python benchmarks/cavity_place_bench.py --task cleaning --held towel,A,B --episodes 2 --pixels 6

records ``sim.cavity_place.<variant>.{places,inside,on,counter,blocked,unreachable,inside_rate}``.
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.guard_ab import middle_pixel  # noqa: E402
from benchmarks.results import record  # noqa: E402
from gentp_cli.sim.episode import reset_episode  # noqa: E402
from gentp_cli.sim.skills import stopped_inside as STOPPED_INSIDE  # noqa: E402

VARIANTS = {"before": (0.0, False), "yaw": (np.pi / 2, False), "after": (np.pi / 2, True)}
OUTCOMES = ("inside", "on", "counter", "blocked", "unreachable")


def set_variant(name: str) -> None:
    """Set the side entry's finger yaw and whether a stopped entry lets go inside."""
    from gentp_cli.sim import clearance, skills
    yaw, guard = VARIANTS[name]
    clearance.SIDE_YAW = yaw
    skills.stopped_inside = STOPPED_INSIDE if guard else (lambda env, target: False)


def outcome(env, held: str, target: str, reason: str) -> str:
    """One place's outcome class (see the module docstring)."""
    from gentp_cli.symbols import evaluate
    if reason != "ok":
        return reason if reason in OUTCOMES else "blocked"
    truth = evaluate(env.symbolic_state(), env.task.names)
    if truth[f"Inside({held},{target})"]:
        return "inside"
    return "on" if truth[f"OnTop({held},{target})"] else "counter"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="cleaning")
    ap.add_argument("--held", default="towel,A,B", help="comma-separated roles to place")
    ap.add_argument("--target", default="microwave")
    ap.add_argument("--episodes", type=int, default=2)
    ap.add_argument("--pixels", type=int, default=6, help="cavity-floor pixels per episode and held role")
    a = ap.parse_args()
    from gentp_cli.data.explore import floor_pixels
    from gentp_cli.sim.oracle_bench import make_env
    from gentp_cli.sim.skills import execute
    env = make_env(a.task, "seen", held_tilt=0.0)
    counts = {v: Counter() for v in VARIANTS}
    for ep in range(a.episodes):
        reset_episode(env, ep)
        f = env.observe()
        floor = floor_pixels(f, f.masks[a.target])
        pixels = floor[np.random.default_rng(ep).choice(len(floor), size=min(a.pixels, len(floor)), replace=False)]
        for held in a.held.split(","):
            for px in pixels:
                for v in VARIANTS:
                    set_variant(v)
                    reset_episode(env, ep)
                    f = env.observe()
                    if not execute(env, f, "pick", middle_pixel(f.masks[held] & (f.depth > 0))).success:
                        counts[v]["pick failed"] += 1
                        continue
                    r = execute(env, env.observe(), "place", tuple(int(x) for x in px))
                    counts[v][outcome(env, held, a.target, r.reason)] += 1
            print(ep, held, {v: dict(c) for v, c in counts.items()}, flush=True)
    set_variant("after")
    cmd = (f"python benchmarks/cavity_place_bench.py --task {a.task} --held {a.held} --target {a.target} "
           f"--episodes {a.episodes} --pixels {a.pixels}")
    for v, c in counts.items():
        places = sum(c[o] for o in OUTCOMES)
        record(f"sim.cavity_place.{v}.places", places, "", cmd)
        for o in OUTCOMES:
            record(f"sim.cavity_place.{v}.{o}", c[o], "", cmd)
        record(f"sim.cavity_place.{v}.inside_rate", round(c["inside"] / max(places, 1), 3), "", cmd,
               "share of the places on the cavity floor that end Inside(held, target)")


if __name__ == "__main__":
    main()
