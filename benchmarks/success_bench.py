"""Success tables of a reproduction run, recorded beside the paper's numbers.

Reads the eval summaries of a ``gentp experiment reproduce`` root (default
runs/reproduce-small), records ``success.<preset>.<task>.<method>.<objects>.{mean,std}`` with the
paper's value in the note, and writes ``benchmarks/RESULTS.reproduce.md``: Tables I-IV as
``gentp report tables --vs-paper`` renders them with the revision, the chain's wall time and trial counts
(appended to RESULTS.md by results.py). Runs nothing in the simulator.

    python benchmarks/success_bench.py [--root runs/reproduce-small]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.results import HERE, load, record, write_markdown  # noqa: E402
from gentp_cli.paths import REPO_ROOT  # noqa: E402
from gentp_cli.provenance import atomic_write_text, git_revision, now_iso  # noqa: E402
from gentp_cli.report.paper_values import paper_success  # noqa: E402
from gentp_cli.report.render import render  # noqa: E402
from gentp_cli.report.results import load_results  # noqa: E402
from gentp_cli.report.tables import all_tables  # noqa: E402

OUT = HERE / "RESULTS.reproduce.md"


def model_settings(trials: list[dict]) -> dict[str, str]:
    """<preset>.<task>.<method>.<objects> -> the transition loss settings of the models that ran
    ``trials`` (so that a table mixing models of two versions of a preset says so)."""
    out: dict[str, set[str]] = {}
    for t in trials:
        try:
            tr = json.loads((Path(t["model"]) / "config.json").read_text())["train"]
        except (OSError, ValueError, KeyError):
            continue
        desc = (f"{tr.get('epochs')} epochs, syb_weight {tr.get('syb_weight')}, "
                f"change_weight {tr.get('change_weight', 0.0)}")
        out.setdefault(f"{t.get('preset')}.{t['task']}.{t['method']}.{t['objects']}", set()).add(desc)
    return {k: " / ".join(sorted(v)) for k, v in out.items()}


def current_folders(eval_root: Path) -> dict[str, list[dict]]:
    """Task folder name -> its current trials (a model retrained since: its old trials left out)."""
    from gentp_cli.plan.evaluate import current_trials, read_trials
    return {f.parent.name: current_trials(read_trials(f)) for f in sorted(eval_root.glob("*/trials.jsonl"))}


def drop_unbacked(summaries: dict[str, dict]) -> None:
    """Remove ``success.*`` keys of these tasks that no current trial backs any more."""
    from benchmarks.results import RESULTS
    data = load()
    keep = {f"success.{k}.{s}" for summary in summaries.values() for k in summary for s in ("mean", "std")}
    gone = [k for k in data if k.startswith("success.") and k.split(".")[2] in summaries and k not in keep]
    for k in gone:
        del data[k]
    if gone:
        atomic_write_text(RESULTS, json.dumps(data, indent=2, sort_keys=True) + "\n")
        print(f"dropped {len(gone)} success key(s) no current trial backs (models retrained since)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", type=Path, default=REPO_ROOT / "runs" / "reproduce-small")
    a = ap.parse_args()
    cmd = f"gentp experiment reproduce --root {a.root}"
    from gentp_cli.plan.evaluate import summarize
    folders = current_folders(a.root / "eval")
    summaries = {task: summarize(trials) for task, trials in folders.items()}
    drop_unbacked(summaries)
    for task, summary in summaries.items():
        settings = model_settings(folders[task])
        for key, v in summary.items():
            preset, task, method, objs = key.split(".")
            paper = paper_success(task, objs, method)
            note = f"{v['trials']} trials, {v['seeds']} training seed(s); paper: " + \
                   ("none" if paper is None else f"{paper:.2f}") + f"; models: {settings.get(key, '?')}"
            record(f"success.{key}.mean", round(v["mean"], 4), "fraction", cmd, note)
            record(f"success.{key}.std", round(v["std"], 4), "fraction", cmd)
    roots = [a.root / "eval"] + ([a.root / "search_time"] if (a.root / "search_time").is_dir() else [])
    tables = render(all_tables(load_results(roots), vs_paper=True), "markdown")
    chain = json.loads((a.root / "chain.json").read_text()) if (a.root / "chain.json").is_file() else {}
    walls = sum(s.get("wall_s", 0.0) for s in chain.get("steps", []))
    head = [f"## Reproduction tables ({a.root.name})", "",
            f"Written {now_iso()[:16]} at revision {git_revision()} from `{a.root}` "
            f"(steps run by the last chain invocation: {walls / 60:.0f} min; see the issue notes for the "
            f"whole run's wall time). `[paper x]` is the paper's value for the cell.", ""]
    atomic_write_text(OUT, "\n".join(head) + tables + "\n")
    write_markdown(load())
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
