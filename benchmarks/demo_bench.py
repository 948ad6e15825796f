"""``make demo`` or ``make test`` from a fresh clone, timed.

Set-up, the cold object library, then the quickstart or the test suite.

Clones this repository (its committed HEAD) into a temporary folder and runs there, in turn,
``make setup`` (venv and packages; system packages are whatever this machine already has),
``make assets`` (the cold library build) and ``make demo`` (``gentp quickstart``) or ``make test``.

    python benchmarks/demo_bench.py [--make demo|test] [--keep DIR]

Records ``quickstart.setup_s``, ``quickstart.assets_cold_s`` and ``quickstart.wall_s`` (demo), or
``tests.make_test_s`` (test: the suite after set-up; the guideline is ~15 min on 2 cores).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from results import record  # noqa: E402

REPO = Path(__file__).resolve().parent.parent


def timed(cmd: list[str], cwd: Path) -> float:
    t0 = time.perf_counter()
    print("+", " ".join(cmd), flush=True)
    proc = subprocess.run(cmd, cwd=cwd, env={k: v for k, v in os.environ.items() if not k.startswith("GENTP_")})
    if proc.returncode:
        sys.exit(f"failed ({proc.returncode}): {' '.join(cmd)}")
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--make", choices=["demo", "test"], default="demo", help="what to time after set-up")
    ap.add_argument("--keep", type=Path, default=None, help="clone here and keep it (default: a temp folder)")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        clone = a.keep or Path(tmp) / "gentp"
        subprocess.run(["git", "clone", "-q", str(REPO), str(clone)], check=True)
        load = f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores at the start"
        setup = timed(["make", "setup"], clone)
        assets = timed(["make", "assets"], clone)
        wall = timed(["make", a.make], clone)
    cmd = f"python benchmarks/demo_bench.py --make {a.make}"
    if a.make == "test":
        record("tests.make_test_s", round(wall, 1), "s", cmd,
               f"make test in a fresh clone after make setup ({setup:.0f} s) and make assets ({assets:.0f} s); "
               f"guideline ~900 s on 2 cores; {load}")
        return
    record("quickstart.setup_s", round(setup, 1), "s", cmd, f"fresh clone, venv + pip from nothing (system packages "
                                                           f"already installed on this machine); {load}")
    record("quickstart.assets_cold_s", round(assets, 1), "s", cmd, "gentp assets build in the fresh clone (cold cache)")
    record("quickstart.wall_s", round(wall, 1), "s", cmd, "make demo = gentp quickstart after setup and assets; "
                                                          "target <= 600 s on 2 cores")


if __name__ == "__main__":
    main()
