"""Where a skill's route stops: each waypoint wanted and reached, and the contacts at the first one
missed (which robot link or held object touches which fixture).

Replays "pick PIXEL, then SKILL PIXEL" from an episode's first frame. Records
``diag.route_contact.<task>.ep<episode>.<skill>-<row>-<col>.{reason, blocked_by}`` (``blocked_by``: the
strongest contact at the missed waypoint that is not between two resting objects, or "-").

    python benchmarks/route_contact_probe.py --task cleaning --episode 3 --pick 78,18 --then place --at 62,102
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.results import record  # noqa: E402
from gentp_cli.sim import motion  # noqa: E402
from gentp_cli.sim.episode import reset_episode  # noqa: E402

ROBOT_PREFIX = "panda"


def contacts(env, min_impulse: float = 1e-3) -> list[tuple[str, str, float]]:
    """(body, body, impulse) of the scene's contacts now, strongest first."""
    out = []
    for c in env.scene.get_contacts():
        imp = float(sum(np.linalg.norm(p.impulse) for p in c.points))
        if imp > min_impulse:
            out.append((c.bodies[0].entity.name, c.bodies[1].entity.name, imp))
    return sorted(out, key=lambda x: -x[2])


def traced_path(log: list):
    """A Mover.path that appends (waypoint, reached, ok, contacts at a miss) to ``log``."""
    def path(self, waypoints, tol=motion.POS_TOL):
        n = len(waypoints)
        for i, (p, R) in enumerate(waypoints):
            ok = self.move(p, R, tol, step=motion.SLOW_STEP_M if i == n - 1 else motion.STEP_M)
            log.append((np.asarray(p), motion.tcp(self.env)[0].copy(), ok, [] if ok else contacts(self.env)))
            if not ok:
                return False
        return True
    return path


def pixel(text: str) -> tuple[int, int]:
    r, c = (int(v) for v in text.split(","))
    return r, c


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="cleaning")
    ap.add_argument("--objects", default="seen")
    ap.add_argument("--episode", type=int, default=0)
    ap.add_argument("--pick", type=pixel, required=True, help="row,col of the first pick")
    ap.add_argument("--then", choices=("pick", "place", "pour"), default="place")
    ap.add_argument("--at", type=pixel, required=True, help="row,col of the second skill")
    a = ap.parse_args()
    from gentp_cli.plan.evaluate import _env
    from gentp_cli.sim import skills
    env = _env(a.task, a.objects, 0.0)
    reset_episode(env, a.episode)
    first = skills.execute(env, env.observe(), "pick", a.pick)
    print(f"pick {a.pick}: {first.reason} ({first.target})")
    log: list = []
    plain, motion.Mover.path = motion.Mover.path, traced_path(log)
    try:
        r = skills.execute(env, env.observe(), a.then, a.at)
    finally:
        motion.Mover.path = plain
    for want, got, ok, touching in log:
        print(f"  want {np.round(want, 3)} got {np.round(got, 3)} {'ok' if ok else 'MISSED'}")
        for x, y, imp in touching:
            print(f"    contact {x} - {y}: {imp:.3f}")
    blocked_by = "-"
    for x, y, _ in (log[-1][3] if log and not log[-1][2] else []):
        if ROBOT_PREFIX in x or ROBOT_PREFIX in y or (env.held and env.held in (x + y)):
            blocked_by = f"{x} - {y}"
            break
    print(f"{a.then} {a.at}: {r.reason}; blocked by {blocked_by}")
    key = f"diag.route_contact.{a.task}.ep{a.episode}.{a.then}-{a.at[0]}-{a.at[1]}"
    cmd = " ".join(["python", "benchmarks/route_contact_probe.py"] + sys.argv[1:])
    record(f"{key}.reason", r.reason, "reason", cmd)
    record(f"{key}.blocked_by", blocked_by, "contact", cmd)


if __name__ == "__main__":
    main()
