"""Search time of `gentp eval search-time` (the appendix protocol) on this machine.

Uses ``--model CKPT`` (a Rearrangement transition checkpoint) or trains a debug one into
/tmp/gentp-plan-bench. Records ``search_time.pruned.<k>.{mean_s,ci95_s}`` (Alg. 1 + merge + branch
and bound + the levels narrowed to the goal, gentp's default search: variant ``bounded``),
``search_time.bounded_last_only.<k>.*`` (narrowing the last level only, no lookahead: variant
``narrowed``), ``search_time.bounded_unnarrowed.<k>.*`` (no narrowing, variant ``unnarrowed``;
until the nineteenth session the ``pruned`` key had no narrowing), ``search_time.merged_nobound.<k>.*`` (Alg. 1
+ merge, without the bound; before 2026-12-18 this was the ``pruned`` key),
``search_time.pruned_nomerge.<k>.*`` (the paper's plain BFS over Alg. 1),
``search_time.beam.<k>.*`` (bounded + ``--beam`` nodes per level, those nearest the goal first),
``search_time.planned.<k>.*`` (bounded + ``--effects --target-pairs --held-pairs``, the search as the
debug and small presets evaluate) and
``search_time.pixelwise.<k>.mean_s``, each with ``.found`` (the share of rollouts whose search
reached the goal) and ``.model_evaluations`` (mean per search); a variant that hits the time limit
is recorded as the limit with ``over_limit`` in the note.

    python benchmarks/plan_bench.py [--model CKPT] [--rollouts 20] [--time-limit 60] [--variants merged,beam]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from results import forget, record  # noqa: E402

PAPER = {1: 0.9, 2: 2.6, 3: 8.9, 4: 21.2, 5: 79.6}


def _debug_checkpoint() -> Path:
    root = Path("/tmp/gentp-plan-bench")
    ck = root / "ours"
    if (ck / "config.json").is_file():
        return ck
    g = str(Path(sys.executable).with_name("gentp"))
    for args in (["gen-data", "pretrain", "--out", root / "pre"], ["gen-data", "explore", "--task", "rearrangement",
                 "--out", root / "exp"], ["train", "pretrain", "--data", root / "pre", "--out", root / "rep"],
                 ["train", "transition", "--data", root / "exp", "--rep", root / "rep", "--out", ck]):
        subprocess.run([g, *map(str, args), "--preset", "debug"] + (["--no-preview"] if args[0] == "gen-data" else []),
                       check=True)
    return ck


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--model", type=Path, default=None)
    ap.add_argument("--rollouts", type=int, default=20)
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--variants", default="bounded,planned,merged,beam,pruned,pixelwise")
    ap.add_argument("--beam", type=int, default=8, help="Nodes per level of the beam variant")
    ap.add_argument("--results", type=Path, default=None,
                    help="Record from this search_time.json (gentp eval search-time --out) instead of searching")
    a = ap.parse_args()
    if a.results is not None:
        import json
        saved = json.loads(a.results.read_text())
        res, model, a.rollouts, a.time_limit = saved["results"], saved["model"], saved["rollouts"], saved["time_limit"]
        a.beam = saved.get("beam", a.beam)
        res = {v: {int(k): r for k, r in d.items()} for v, d in res.items()}
        cmd = f"gentp eval search-time --model {model} --rollouts {a.rollouts} --time-limit {a.time_limit}"
        run = {"revision": saved.get("revision"), "measured_at": saved.get("written_at")}
    else:
        from gentp_cli.plan.search_time import SearchTimeConfig, run_search_time
        model = a.model or _debug_checkpoint()
        res = run_search_time(SearchTimeConfig(model, a.rollouts, (1, 2, 3, 4, 5), a.time_limit,
                                               tuple(a.variants.split(",")), Path("/tmp/gentp-plan-bench/st"), a.beam))
        cmd = (f"python benchmarks/plan_bench.py --model {model} --rollouts {a.rollouts} --time-limit {a.time_limit}"
               f" --variants {a.variants} --beam {a.beam}")
        run = {}
    for variant, key in (("bounded", "pruned"), ("narrowed", "bounded_last_only"), ("unnarrowed", "bounded_unnarrowed"),
                         ("merged", "merged_nobound"),
                         ("beam", "beam"), ("planned", "planned"),
                         ("pruned", "pruned_nomerge"), ("pixelwise", "pixelwise")):
        for k, r in res.get(variant, {}).items():
            over = r.get("over_limit")
            mean = a.time_limit if r["mean_s"] is None else r["mean_s"]
            note = (f"paper (GPU, pruned): {PAPER[k]} s; " if key == "pruned" else "") + \
                   (f"{a.beam} nodes per level; " if key == "beam" else "") + \
                   (f"over the {a.time_limit:.0f} s limit" if over else f"{r.get('found', 0)}/{r.get('n', 0)} found")
            record(f"search_time.{key}.{k}.mean_s", round(mean, 4), "s", cmd, note, **run)
            if over:                                    # an earlier run's figures of this cell would mislead
                forget([f"search_time.{key}.{k}.{f}" for f in ("ci95_s", "model_evaluations", "found")])
                continue
            if r["ci95_s"] is not None:
                record(f"search_time.{key}.{k}.ci95_s", round(r["ci95_s"], 4), "s", cmd, **run)
            if r.get("model_evaluations") is not None:
                record(f"search_time.{key}.{k}.model_evaluations", round(r["model_evaluations"], 1),
                       "model evaluations (mean over rollouts)", cmd, **run)
            if r.get("n"):
                record(f"search_time.{key}.{k}.found", round(r.get("found", 0) / r["n"], 3),
                       "fraction of rollouts whose search reached the goal", cmd, note, **run)


if __name__ == "__main__":
    main()
