"""Throughput of ``gentp gen-data``: pretraining frames/s and exploration steps/s with 1 and 2
workers, end to end through the command line (each run in a fresh folder, no preview).

The figure is what ``gen-data`` itself reports: items made over the wall time of the shard
plan, which includes building the simulator and the first render in every worker (about
10-15 s a process on lavapipe), so larger runs give higher rates.

    python benchmarks/data_bench.py [--frames 96] [--trajectories 8] [--steps 10]

Records ``gen_data.pretrain_fps_1w``, ``gen_data.pretrain_fps_2w``,
``gen_data.explore_steps_per_s_1w`` and ``gen_data.explore_steps_per_s_2w``.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from results import record  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
RATE = re.compile(r"made (\d+) (frames|steps) in ([\d.]+) s \(([\d.]+) ")


def gen(args: list[str]) -> tuple[int, float, float]:
    """Run ``gentp gen-data ...``; (items, seconds, items/s) from its summary line."""
    proc = subprocess.run([sys.executable, "-m", "gentp_cli.cli_data", "gen-data", *args, "--no-preview"],
                          capture_output=True, text=True, cwd=str(REPO))
    m = RATE.search(proc.stdout)
    if proc.returncode != 0 or m is None:
        raise SystemExit(f"gen-data failed ({proc.returncode}):\n{proc.stderr[-3000:]}\n{proc.stdout}")
    return int(m.group(1)), float(m.group(3)), float(m.group(4))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=96, help="pretraining frames per run (train split)")
    ap.add_argument("--trajectories", type=int, default=8, help="exploration trajectories per run")
    ap.add_argument("--steps", type=int, default=10, help="skills per trajectory")
    ap.add_argument("--task", default="rearrangement")
    a = ap.parse_args()
    load = f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores at the start"
    with tempfile.TemporaryDirectory() as tmp:
        for w in (1, 2):
            pre = ["pretrain", "--train-frames", str(a.frames), "--val-frames", "0", "--shard-size", "16"]
            cmd = pre + ["--workers", str(w)]
            n, s, rate = gen(cmd + ["--out", f"{tmp}/p{w}"])
            print(f"pretrain, {w} worker(s): {n} frames in {s:.1f} s = {rate:.2f} frames/s")
            record(f"gen_data.pretrain_fps_{w}w", round(rate, 3), "frames/s", "gentp gen-data " + " ".join(cmd),
                   note=f"{n} frames, {s:.1f} s wall incl. simulator start in each worker; {load}")
            exp = ["explore", "--task", a.task, "--trajectories", str(a.trajectories), "--steps", str(a.steps),
                   "--shard-size", "2"]
            cmd = exp + ["--workers", str(w)]
            n, s, rate = gen(cmd + ["--out", f"{tmp}/e{w}"])
            print(f"explore {a.task}, {w} worker(s): {n} steps in {s:.1f} s = {rate:.2f} steps/s")
            record(f"gen_data.explore_steps_per_s_{w}w", round(rate, 3), "steps/s", "gentp gen-data " + " ".join(cmd),
                   note=f"{n} steps, {s:.1f} s wall incl. simulator start in each worker; {load}")


if __name__ == "__main__":
    main()
