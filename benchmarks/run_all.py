"""``make bench``: run every benchmark script in turn (each records into results.json/RESULTS.md).

    python benchmarks/run_all.py [--full]

``--full`` adds the hours-long ones on the small preset: train_bench.py (data, pretraining and
the five Cooking transition models), then the small reproduction's search time and success
tables (``gentp experiment reproduce --preset small`` must have run; see RESULTS.md), and the
fresh-clone timings of ``make demo`` and ``make test`` (demo_bench.py).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
SCRIPTS = ["sim_bench.py", "data_bench.py", "scale_bench.py"]
FULL = [["train_bench.py", "--preset", "small", "--task", "cooking", "--threads", "1"],
        ["plan_bench.py", "--model", "runs/reproduce-small/train/rearrangement-ours-s0", "--rollouts", "10",
         "--time-limit", "60"],
        ["success_bench.py"],
        ["demo_bench.py"],
        ["demo_bench.py", "--make", "test"]]


def main() -> int:
    runs = [[name] for name in SCRIPTS] + (FULL if "--full" in sys.argv[1:] else [])
    status = 0
    for name, *args in runs:
        path = HERE / name
        if not path.exists():
            print(f"[bench] skipping {name}: not present")
            continue
        print(f"[bench] {name} {' '.join(args)}", flush=True)
        status |= subprocess.call([sys.executable, str(path), *args], cwd=HERE.parent)
    return status


if __name__ == "__main__":
    sys.exit(main())
