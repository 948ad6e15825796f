"""How much of a held object the camera sees at the home pose, and at other candidate poses.

After a successful oracle pick of ``--target`` (Cooking: the food), counts the target's visible
pixels in the frame at the home pose against the pixels it showed on the table before the pick,
then moves the held object to each candidate of ``--candidates`` and counts again: a TCP position
"x,y,z" (gripper pointing down), or a tilt "tilt:AXIS:RAD" at the home position (the hand rotated
by RAD about the world axis x or y), each from the home pose. A held object the camera cannot see cannot be read Cooked or Soaked, and the next
frame's encoding then says "raw" (``benchmarks/oracle_path_diag.py``: the second pick "uncooks"
the food). This measures that cause; it changes nothing in the skills.

Records ``diag.held_view.<task>.<target>.<pose>.visible_share`` (median over picks of visible
pixels / pixels before the pick) and ``.visible_any`` (share of picks with any pixel visible).

    python benchmarks/held_view_probe.py --task cooking --target food --episodes 6
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.results import record  # noqa: E402
from gentp_cli.sim.episode import reset_episode  # noqa: E402
from gentp_cli.sim.motion import Mover, rot_axis, tcp  # noqa: E402
from gentp_cli.sim.oracle import oracle_pixel  # noqa: E402
from gentp_cli.sim.oracle_bench import make_env  # noqa: E402
from gentp_cli.sim.skills import execute  # noqa: E402

DEFAULT_CANDIDATES = ("-0.30,0.0,0.30;0.0,0.0,0.25;0.1,0.2,0.25;-0.1,0.35,0.25;"
                      "tilt:y:0.6;tilt:x:0.8;tilt:x:-0.8;tilt:x:-1.2")
AXES = {"x": np.array([1.0, 0.0, 0.0]), "y": np.array([0.0, 1.0, 0.0])}


def parse_candidates(text: str) -> list[str]:
    """"x,y,z;tilt:x:-0.8;..." -> the candidates, checked."""
    out = [part.strip() for part in text.split(";") if part.strip()]
    for part in out:
        bits = part.split(":")
        ok = (len(bits) == 3 and bits[0] == "tilt" and bits[1] in AXES) or len(part.split(",")) == 3
        if not ok:
            raise SystemExit(f"candidate {part!r} is neither x,y,z nor tilt:x|y:RAD")
    return out


def candidate_pose(part: str, home_p: np.ndarray, home_R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """TCP position and rotation of one candidate."""
    if part.startswith("tilt:"):
        _, axis, angle = part.split(":")
        return home_p, rot_axis(AXES[axis], float(angle)) @ home_R
    return np.array([float(v) for v in part.split(",")]), home_R


def visible(env, name: str) -> int:
    """Pixels of ``name`` in a frame rendered now."""
    mask = env.observe().masks.get(name)
    return 0 if mask is None else int(mask.sum())


def probe_episode(env, seed: int, target: str, poses: list[str]) -> dict | None:
    """Visible pixels of ``target`` before the pick, at home, and at each pose; None when the
    oracle pick fails."""
    reset_episode(env, seed)
    frame = env.observe()
    before = int(frame.masks[target].sum())
    pixel = oracle_pixel(env, frame, "pick", target)
    if pixel is None or before == 0 or not execute(env, frame, "pick", pixel).success:
        return None
    row = {"before": before, "home": visible(env, target)}
    mover = Mover(env)
    mover.grip = -1.0
    home_p, home_R = tcp(env)
    for part in poses:
        reached = mover.move(*candidate_pose(part, home_p, home_R), tol=0.03)
        row[part] = visible(env, target) if reached else None
        mover.move(home_p, home_R, tol=0.03)
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="cooking")
    ap.add_argument("--target", default="food", help="role to pick (default food)")
    ap.add_argument("--objects", default="seen")
    ap.add_argument("--episodes", type=int, default=6)
    ap.add_argument("--candidates", default=DEFAULT_CANDIDATES, help='"x,y,z;x,y,z" TCP positions')
    ap.add_argument("--no-record", action="store_true")
    args = ap.parse_args()
    poses = parse_candidates(args.candidates)
    env = make_env(args.task, args.objects)
    rows = [r for s in range(args.episodes) if (r := probe_episode(env, s, args.target, poses))]
    print(f"{len(rows)} of {args.episodes} oracle picks of {args.target} succeeded")
    for key in ["home", *poses]:
        shares = [r[key] / r["before"] for r in rows if r.get(key) is not None]
        if not shares:
            print(f"{key:>18}: unreachable")
            continue
        med, anyv = float(np.median(shares)), float(np.mean([s > 0 for s in shares]))
        print(f"{key:>18}: visible share median {med:.2f}, any pixel in {anyv:.2f} of {len(shares)}")
        if not args.no_record:
            base = f"diag.held_view.{args.task}.{args.target}.{key.replace(',', '_').replace(':', '_')}"
            cmd = f"python benchmarks/held_view_probe.py --task {args.task} --target {args.target} --episodes {args.episodes}"
            record(f"{base}.visible_share", med, "visible pixels / pixels before the pick (median)", cmd,
                   note=f"{len(shares)} oracle picks, {args.objects} objects; 'home' is the skills' home pose")
            record(f"{base}.visible_any", anyv, "share of picks with any pixel of the held object visible", cmd)


if __name__ == "__main__":
    main()
