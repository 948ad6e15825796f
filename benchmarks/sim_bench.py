"""Simulator benchmarks on this machine, recorded with ``benchmarks/results.py``.

    python benchmarks/sim_bench.py            # full: 20 oracle episodes per (task, layout, objects)
    python benchmarks/sim_bench.py --quick    # smoke run: 3 episodes, shorter render runs
    python benchmarks/sim_bench.py --only render,skills --results /tmp/r.json

Keys written:

* ``sim.render_fps``: 128x128 RGB + depth + segmentation frames per second through
  ``env.observe()`` (median over runs, after one warm-up render).
* ``sim.skills_per_s``: skills per second while executing oracle episodes (all skills / all
  episode wall time, resets and renders included; execution-only rate in the note).
* ``assets.build_cold_s`` / ``assets.build_cached_s``: ``gentp assets build --out <tmp>`` into
  an empty folder, then again into the same folder (wall time of the command).
* ``oracle.<task>.<objects>.success``: oracle success rate, for task in rearrangement, cleaning,
  cooking-l1, cooking-l2, cooking-l3 and objects in seen, unseen1.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

import results  # noqa: E402  (benchmarks/results.py)

SECTIONS = ("render", "skills", "assets", "oracle")
ORACLE_TASKS = [("rearrangement", None, None), ("cleaning", None, None), ("cooking", "l1", "1"),
                ("cooking", "l2", "2"), ("cooking", "l3", "3")]
OBJECT_SETS = ("seen", "unseen1")


def log(msg: str) -> None:
    print(f"[sim_bench] {msg}", flush=True)


def bench_render(runs: int, frames: int) -> None:
    from gentp_cli.sim.oracle_bench import make_env
    env = make_env("cooking", "seen", layout="l1")
    try:
        env.reset(seed=0)
        env.observe()                                  # warm-up: lavapipe compiles shaders once
        shape = env.observe().rgb.shape
        rates = []
        for _ in range(runs):
            t0 = time.perf_counter()
            for _ in range(frames):
                env.observe()
            rates.append(frames / (time.perf_counter() - t0))
    finally:
        env.close()
    fps = statistics.median(rates)
    log(f"render: {fps:.1f} frames/s (runs: {', '.join(f'{r:.1f}' for r in rates)})")
    results.record("sim.render_fps", round(fps, 2), "frames/s",
                   f"python benchmarks/sim_bench.py --only render  # {runs} runs x {frames} frames",
                   note=f"{shape[0]}x{shape[1]} RGB+depth+seg via env.observe() (CPU sim, lavapipe); "
                        f"median of {runs} runs of {frames} frames after one warm-up render")


def bench_skills(episodes_per_case: int) -> None:
    from gentp_cli.sim import episode as episode_mod
    from gentp_cli.sim.oracle_bench import make_env
    skill_time = [0.0]
    real_execute = episode_mod.execute

    def timed_execute(*args, **kw):
        t0 = time.perf_counter()
        try:
            return real_execute(*args, **kw)
        finally:
            skill_time[0] += time.perf_counter() - t0

    n_skills, wall, wins, n_eps = 0, 0.0, 0, 0
    episode_mod.execute = timed_execute
    try:
        for task, layout, _ in ORACLE_TASKS:
            env = make_env(task, "seen", layout=layout)
            try:
                env.reset(seed=0)
                env.observe()                          # keep the one-off shader compile out of the timing
                for k in range(episodes_per_case):
                    t0 = time.perf_counter()
                    ep = episode_mod.run_oracle_episode(env, 1000 + k)
                    wall += time.perf_counter() - t0
                    n_skills += len(ep.steps)
                    wins += ep.success
                    n_eps += 1
            finally:
                env.close()
    finally:
        episode_mod.execute = real_execute
    rate, exec_rate = n_skills / wall, n_skills / max(skill_time[0], 1e-9)
    log(f"skills: {rate:.2f} skills/s over {n_skills} skills in {n_eps} episodes ({wins} successful); "
        f"execution only {exec_rate:.2f} skills/s")
    results.record("sim.skills_per_s", round(rate, 3), "skills/s",
                   f"python benchmarks/sim_bench.py --only skills  # {episodes_per_case} oracle episode(s) per "
                   f"task/layout, seeds 1000+",
                   note=f"{n_skills} skills in {n_eps} oracle episodes over rearrangement, cleaning, cooking l1-l3 "
                        f"({wins} successful); wall time includes resets and renders; execution alone "
                        f"{exec_rate:.2f} skills/s")


def _gentp() -> str:
    exe = Path(sys.executable).with_name("gentp")
    return str(exe) if exe.exists() else "gentp"


def bench_assets(tmp: Path) -> None:
    out = tmp / "assets-bench"
    cmd = [_gentp(), "assets", "build", "--out", str(out)]
    times = []
    for label in ("cold", "cached"):
        log(f"assets: {label} build into {out} ...")
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True)
        times.append(time.perf_counter() - t0)
        if proc.returncode != 0:
            raise SystemExit(f"gentp assets build failed ({proc.returncode}):\n{proc.stderr[-2000:]}")
        summary = [ln for ln in proc.stdout.splitlines() if "CoACD" in ln]
        log(f"assets: {label} build {times[-1]:.1f} s; {summary[0].strip() if summary else ''}")
    cold, cached = times
    results.record("assets.build_cold_s", round(cold, 1), "s", "gentp assets build --out <empty tmp folder>",
                   note="whole command wall time, empty CoACD cache")
    results.record("assets.build_cached_s", round(cached, 2), "s", "gentp assets build --out <same folder again>",
                   note="whole command wall time (incl. Python start-up), every decomposition cached")


def bench_oracle(episodes: int, tmp: Path, quiet: bool) -> None:
    from gentp_cli.sim.oracle_bench import run_bench_oracle
    for task, layout, number in ORACLE_TASKS:
        key_task = task if layout is None else f"{task}-{layout}"
        for objects in OBJECT_SETS:
            out = tmp / "oracle" / f"{key_task}-{objects}"
            sink = io.StringIO()
            t0 = time.perf_counter()
            with contextlib.redirect_stdout(sink) if quiet else contextlib.nullcontext():
                res = run_bench_oracle(task, layout, objects, episodes, 0, False, out)
            wall = time.perf_counter() - t0
            layout_opt = f" --layout {number}" if number else ""
            command = f"gentp bench oracle --task {task}{layout_opt} --objects {objects} --episodes {episodes}"
            fails = [f"{e['seed']}" for e in res["episodes_detail"] if not e["success"]]
            log(f"oracle {key_task} {objects}: {res['successes']}/{episodes} in {wall:.0f} s"
                + (f" (failed seeds: {', '.join(fails)})" if fails else ""))
            results.record(f"oracle.{key_task}.{objects}.success", round(res["success_rate"], 4), "fraction",
                           command, note=f"{res['successes']}/{episodes} episodes, seeds 0-{episodes - 1}"
                           + (f"; failed seeds {', '.join(fails)}" if fails else ""))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true",
                    help="smoke run: 3 oracle episodes, 3 render runs of 30 frames, 1 skill episode per task")
    ap.add_argument("--episodes", type=int, default=None, help="oracle episodes per case (default 20; 3 with --quick)")
    ap.add_argument("--only", default=",".join(SECTIONS), help=f"comma-separated sections of {', '.join(SECTIONS)}")
    ap.add_argument("--results", type=Path, default=None,
                    help="results file to update (default benchmarks/results.json; RESULTS.md is written beside it)")
    ap.add_argument("--verbose", action="store_true", help="print every oracle episode line")
    args = ap.parse_args(argv)
    only = [s.strip() for s in args.only.split(",") if s.strip()]
    unknown = [s for s in only if s not in SECTIONS]
    if unknown:
        ap.error(f"unknown section(s) {', '.join(unknown)}; valid: {', '.join(SECTIONS)}")
    episodes = args.episodes if args.episodes is not None else (3 if args.quick else 20)
    if episodes < 1:
        ap.error("--episodes must be at least 1")
    if args.results is not None:
        results.RESULTS = args.results.resolve()
        results.RESULTS_MD = results.RESULTS.with_name("RESULTS.md")
        results.RESULTS.parent.mkdir(parents=True, exist_ok=True)
    log(f"results -> {results.RESULTS}; sections {', '.join(only)}; oracle episodes {episodes}")
    t_all = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="gentp-bench-") as tmp_name:
        tmp = Path(tmp_name)
        for section in SECTIONS:
            if section not in only:
                continue
            t0 = time.perf_counter()
            if section == "render":
                bench_render(runs=3 if args.quick else 5, frames=30 if args.quick else 60)
            elif section == "skills":
                bench_skills(episodes_per_case=1 if args.quick else 2)
            elif section == "assets":
                bench_assets(tmp)
            elif section == "oracle":
                bench_oracle(episodes, tmp, quiet=not args.verbose)
            log(f"{section} done in {time.perf_counter() - t0:.0f} s")
    log(f"all done in {time.perf_counter() - t_all:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
