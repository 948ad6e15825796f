"""``make bench``: run every benchmark script in turn (each records into results.json/RESULTS.md).

    python benchmarks/run_all.py [--quick]
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
SCRIPTS = ["sim_bench.py", "data_bench.py", "scale_bench.py"]


def main() -> int:
    extra = sys.argv[1:]
    status = 0
    for name in SCRIPTS:
        path = HERE / name
        if not path.exists():
            print(f"[bench] skipping {name}: not present")
            continue
        print(f"[bench] {name} {' '.join(extra)}", flush=True)
        status |= subprocess.call([sys.executable, str(path), *extra])
    return status


if __name__ == "__main__":
    sys.exit(main())
