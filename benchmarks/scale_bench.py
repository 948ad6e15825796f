"""Ray overhead of ``gentp gen-data``: pretraining frames/s with 2 workers through the local
backend and through a local Ray cluster (``--backend ray``), same config, measured back to back.

    python benchmarks/scale_bench.py [--frames 96]

Records ``scale.gen_data.local_2w_fps`` (also as ``gen_data.pretrain_fps_2w``: the same
measurement as data_bench.py's, rerun here so both share the machine's state),
``scale.gen_data.ray_2w_fps`` and ``scale.gen_data.ray_overhead_pct`` (100 * (local / ray - 1)). Ray starts its own local instance (a few seconds, included, as a user sees it)
and runs its workers at nice 15: the figure is only meaningful on an otherwise idle machine.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from data_bench import gen  # noqa: E402
from results import record  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=96, help="pretraining frames per run (train split)")
    a = ap.parse_args()
    load = f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores at the start"
    pre = ["pretrain", "--train-frames", str(a.frames), "--val-frames", "0", "--shard-size", "16", "--workers", "2"]
    rates = {}
    with tempfile.TemporaryDirectory() as tmp:
        for backend in ("local", "ray"):
            cmd = pre + ["--backend", backend]
            n, s, rate = gen(cmd + ["--out", f"{tmp}/{backend}"])
            rates[backend] = rate
            print(f"pretrain, 2 workers, {backend}: {n} frames in {s:.1f} s = {rate:.2f} frames/s")
            record(f"scale.gen_data.{backend}_2w_fps", round(rate, 3), "frames/s", "gentp gen-data " + " ".join(cmd),
                   note=f"{n} frames, {s:.1f} s wall incl. worker start; {load}")
            if backend == "local":      # the same measurement as data_bench.py's, taken beside Ray's
                record("gen_data.pretrain_fps_2w", round(rate, 3), "frames/s", "gentp gen-data " + " ".join(cmd),
                       note=f"{n} frames, {s:.1f} s wall incl. worker start; measured by scale_bench.py; {load}")
    over = 100.0 * (rates["local"] / rates["ray"] - 1.0)
    record("scale.gen_data.ray_overhead_pct", round(over, 1), "%", "python benchmarks/scale_bench.py",
           note="ray_2w_fps vs local_2w_fps (the gen_data.pretrain_fps_2w measurement), back to back")


if __name__ == "__main__":
    main()
