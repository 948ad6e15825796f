"""The guarded skills (sim/skills.py ``stopped_above``) against skills that give up on contact.

Two scenarios, each from the middle pixel of a mask (the mask pixel nearest its centroid):

* ``place``: pick the held role, place it at a pixel of the target's mask (the middle one, then
  ``--pixels`` - 1 drawn at random); counts the place outcomes and whether the held role ends
  ``OnTop(held, target)``.
* ``repick``: pick the held role, place it at the target's middle pixel, pick it again at the
  middle of its mask there (food in the pan); counts the second pick's outcomes and whether the
  held role ends ``InHand``.

Each measured skill runs once with the guard and once without it (``GUARD_Z`` < 0 turns it off,
for the measured skill only), from the same reset episode.

    python benchmarks/guard_ab.py --scenario place --task cooking --held food --target bowl --episodes 6
    python benchmarks/guard_ab.py --scenario repick --task cooking --held food --target pan --episodes 6

records ``diag.guard.<scenario>.<task>.<held>-<target>.<guarded|unguarded>.{skills,ok,blocked,goal}``.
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


def visible(frame, name: str) -> np.ndarray:
    return frame.masks[name] & (frame.depth > 0)


def run(env, seed: int, steps: list[tuple[str, str | tuple[int, int]]], guarded: bool) -> str | None:
    """Reset and run ``steps`` ((skill, pixel or the name whose middle pixel to use)); the last one
    with the guard on or off. The last step's reason; None when an earlier step failed."""
    from gentp_cli.sim import skills
    env.reset(seed=seed)
    for i, (skill, at) in enumerate(steps):
        f = env.observe()
        px = middle_pixel(visible(f, at)) if isinstance(at, str) else at
        if px is None:
            return None
        last, keep = i == len(steps) - 1, skills.GUARD_Z
        skills.GUARD_Z = keep if guarded or not last else -1.0
        try:
            r = skills.execute(env, f, skill, px)
        finally:
            skills.GUARD_Z = keep
        if not last and not r.success:
            return None
    return r.reason


def scenarios(a, env, ep: int) -> list[tuple[list, str]]:
    """The step lists to measure in episode ``ep`` and the atom that says the skill did its job."""
    if a.scenario == "repick":
        return [([("pick", a.held), ("place", a.target), ("pick", a.held)], f"InHand({a.held})")]
    env.reset(seed=ep)
    f = env.observe()
    tmask = visible(f, a.target)
    if not tmask.any():
        return []
    rc = np.argwhere(tmask)
    rng = np.random.default_rng(ep)
    pixels = [middle_pixel(tmask)] + [tuple(int(v) for v in rc[i]) for i in rng.choice(len(rc), a.pixels - 1)]
    return [([("pick", a.held), ("place", px)], f"OnTop({a.held},{a.target})") for px in pixels]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", choices=("place", "repick"), default="place")
    ap.add_argument("--task", default="cooking")
    ap.add_argument("--held", default="food")
    ap.add_argument("--target", default="bowl")
    ap.add_argument("--objects", default="seen,unseen1,unseen2,unseen3")
    ap.add_argument("--episodes", type=int, default=10, help="Episodes per object set.")
    ap.add_argument("--pixels", type=int, default=2, help="place: target pixels per episode (the middle one first).")
    a = ap.parse_args()
    from gentp_cli.sim.oracle_bench import make_env
    from gentp_cli.symbols import evaluate
    counts = {g: Counter() for g in ("guarded", "unguarded")}
    for objs in a.objects.split(","):
        env = make_env(a.task, objs)
        for ep in range(a.episodes):
            for steps, atom in scenarios(a, env, ep):
                for g, c in counts.items():
                    reason = run(env, ep, steps, g == "guarded")
                    if reason is None:
                        continue
                    c["skills"] += 1
                    c["ok"] += reason == "ok"
                    c["blocked"] += reason == "blocked"
                    c["goal"] += bool(evaluate(env.symbolic_state(), env.task.names).get(atom, False))
            print(objs, ep, {g: dict(c) for g, c in counts.items()}, flush=True)
        env.close()
    cmd = "python benchmarks/guard_ab.py " + " ".join(sys.argv[1:])
    for g, c in counts.items():
        for k in ("skills", "ok", "blocked", "goal"):
            record(f"diag.guard.{a.scenario}.{a.task}.{a.held}-{a.target}.{g}.{k}", c[k], "skills", cmd)
    print({g: dict(c) for g, c in counts.items()})


if __name__ == "__main__":
    main()
