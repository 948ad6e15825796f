"""The guarded place (sim/skills.py ``stopped_above``) against the place that gives up on contact.

For each episode: reset, pick the held role at the middle pixel of its mask, then place it at a
pixel of the target's mask (the middle one, then ``--pixels`` - 1 drawn at random, each from the
state right after the pick: the env is reset and the pick redone), once with the guard and once
without it (``GUARD_Z`` < 0 turns it off). Counts the place outcomes and whether the held role ends
on the target (``OnTop(held, target)`` from the true predicates).

    python benchmarks/place_guard_ab.py --task cooking --held food --target bowl --episodes 10

records ``diag.place_guard.<task>.<held>-<target>.<guarded|unguarded>.{places,ok,blocked,on_target}``.
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.results import record  # noqa: E402


def middle_pixel(mask: np.ndarray) -> tuple[int, int] | None:
    """The mask pixel nearest the mask's centroid (None for an empty mask)."""
    rc = np.argwhere(mask)
    if len(rc) == 0:
        return None
    return tuple(int(v) for v in rc[np.argmin(((rc - rc.mean(0)) ** 2).sum(1))])


def trial(env, seed: int, held: str, target: str, pick_px, place_px, guarded: bool) -> tuple[str, bool]:
    """Reset, pick, place at ``place_px``: (the place's reason, whether held ends OnTop target)."""
    from gentp_cli.sim import skills
    from gentp_cli.symbols import evaluate
    env.reset(seed=seed)
    r = skills.execute(env, env.observe(), "pick", pick_px)
    if not r.success or env.held != held:
        return "pick failed", False
    keep = skills.GUARD_Z
    skills.GUARD_Z = keep if guarded else -1.0
    try:
        r = skills.execute(env, env.observe(), "place", place_px)
    finally:
        skills.GUARD_Z = keep
    truth = evaluate(env.symbolic_state(), env.task.names)
    return r.reason, bool(truth.get(f"OnTop({held},{target})", False))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="cooking")
    ap.add_argument("--held", default="food")
    ap.add_argument("--target", default="bowl")
    ap.add_argument("--objects", default="seen,unseen1,unseen2,unseen3")
    ap.add_argument("--episodes", type=int, default=10, help="Episodes per object set.")
    ap.add_argument("--pixels", type=int, default=2, help="Place pixels per episode (the middle one first).")
    a = ap.parse_args()
    from gentp_cli.sim.oracle_bench import make_env
    counts = {g: Counter() for g in ("guarded", "unguarded")}
    for objs in a.objects.split(","):
        env = make_env(a.task, objs)
        for ep in range(a.episodes):
            env.reset(seed=ep)
            f = env.observe()
            pick_px = middle_pixel(f.masks[a.held] & (f.depth > 0))
            tmask = f.masks[a.target] & (f.depth > 0)
            first = middle_pixel(tmask)
            if pick_px is None or first is None:
                continue
            rng = np.random.default_rng(ep)
            rc = np.argwhere(tmask)
            pixels = [first] + [tuple(int(v) for v in rc[i]) for i in rng.choice(len(rc), a.pixels - 1)]
            for px in pixels:
                for g in counts:
                    reason, on = trial(env, ep, a.held, a.target, pick_px, px, g == "guarded")
                    if reason == "pick failed":
                        continue
                    c = counts[g]
                    c["places"] += 1
                    c["ok"] += reason == "ok"
                    c["blocked"] += reason == "blocked"
                    c["on_target"] += on
            print(objs, ep, {g: dict(c) for g, c in counts.items()}, flush=True)
        env.close()
    cmd = "python benchmarks/place_guard_ab.py " + " ".join(sys.argv[1:])
    for g, c in counts.items():
        for k in ("places", "ok", "blocked", "on_target"):
            record(f"diag.place_guard.{a.task}.{a.held}-{a.target}.{g}.{k}", c[k], "places", cmd)
    print({g: dict(c) for g, c in counts.items()})


if __name__ == "__main__":
    main()
