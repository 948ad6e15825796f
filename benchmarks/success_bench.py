"""Success tables of a reproduction run, recorded beside the paper's numbers.

Reads the eval summaries of a ``gentp experiment reproduce`` root (default
runs/reproduce-small) and merges their cells into the committed archive
``benchmarks/reproduce/summary.json`` (one ``<preset>.<task>.<method>.<objects>`` entry per cell, as
``gentp eval`` writes summary.json, with the revision and date it was measured at): a cell on disk
replaces the archived one when it has at least as many trials. The archive outlives ``runs/`` (the
workplace has been reset with every model and trial gone), so a session that reruns one method
does not lose the others' cells (likewise Table IV's ``search_time.json``, the later one kept). Records ``success.<preset>.<task>.<method>.<objects>.{mean,std}``
for the cells it changed, with the paper's value in the note, and writes
``benchmarks/RESULTS.reproduce.md``: Tables I-IV as ``gentp report tables --vs-paper`` renders
them from the archive and the root (appended to RESULTS.md by results.py). Runs nothing in the
simulator.

``--label L`` keeps a run with other eval settings apart (say the ``small`` preset's
``--reground --effects``, from session 28 on): its archive is ``benchmarks/reproduce-L/summary.json``,
its keys ``success.<preset>-L.<task>.<method>.<objects>.{mean,std}`` and its tables
``benchmarks/RESULTS.L.md``, so that its cells never replace or mix with the unlabelled ones.

    python benchmarks/success_bench.py [--root runs/reproduce-small] [--label reground-effects]
    gentp report tables --results benchmarks/reproduce --results runs/reproduce-small/eval --vs-paper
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
ARCHIVE = HERE / "reproduce" / "summary.json"
CELL_FIELDS = ("mean", "std", "trials", "seeds")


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


def merge_archive(archive: dict[str, dict], summaries: dict[str, dict], stamp: dict[str, str]) -> list[str]:
    """Put each summary cell (key -> {mean, std, trials, seeds, ...}) into ``archive`` where it has at
    least as many trials as the archived one (``stamp``: revision and date added to it); the keys it
    changed, in order."""
    changed = []
    for summary in summaries.values():
        for key, v in summary.items():
            old = archive.get(key)
            if old is None or int(v.get("trials", 0)) >= int(old.get("trials", 0)):
                if old is None or any(old.get(f) != v.get(f) for f in CELL_FIELDS):
                    changed.append(key)
                archive[key] = {**{f: v[f] for f in CELL_FIELDS if f in v},
                                **({"pooled": v["pooled"]} if v.get("pooled") else {}), **stamp}
    return changed


def archive_search_time(root: Path, into: Path = ARCHIVE.parent / "search_time.json") -> bool:
    """Copy ``root/search_time/search_time.json`` into the archive when it was written later than the
    archived one (Table IV; its model then is the chain's seed-0 Ours); True when copied."""
    src = root / "search_time" / "search_time.json"
    if not src.is_file():
        return False
    new = json.loads(src.read_text())
    old = json.loads(into.read_text()) if into.is_file() else {}
    if str(new.get("written_at", "")) < str(old.get("written_at", "")):
        return False
    atomic_write_text(into, json.dumps(new, indent=2, sort_keys=True) + "\n")
    return True


def settings_line(folders: dict[str, list[dict]]) -> str:
    """' Trials of the root searched with: ...' -- the beyond-the-paper eval settings its trials
    recorded (each distinct combination once), or '' when there are no trials."""
    combos = set()
    for trials in folders.values():
        for t in trials:
            on = [k for k in ("partial", "reground", "replan") if t.get(k)]
            on += [k for k in ("effects",) if (t.get("sampler") or {}).get(k)]
            combos.add(", ".join(f"--{k}" for k in on) or "the paper's search")
    return f" Trials of the root searched with: {'; '.join(sorted(combos))}." if combos else ""


def labelled(label: str | None) -> tuple[Path, Path]:
    """(archive file, tables file) of a run labelled ``label`` (None: the unlabelled ones)."""
    if label is None:
        return ARCHIVE, OUT
    return HERE / f"reproduce-{label}" / "summary.json", HERE / f"RESULTS.{label}.md"


def relabel(summary: dict[str, dict], label: str | None) -> dict[str, dict]:
    """``summary`` with each ``<preset>.<task>.<method>.<objects>`` key's preset made ``<preset>-<label>``."""
    if label is None:
        return summary
    out = {}
    for key, v in summary.items():
        preset, rest = key.split(".", 1)
        out[f"{preset}-{label}.{rest}"] = v
    return out


def read_archive(path: Path = ARCHIVE) -> dict[str, dict]:
    """The archived cells (empty when there is no archive yet)."""
    return json.loads(path.read_text()) if path.is_file() else {}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", type=Path, default=REPO_ROOT / "runs" / "reproduce-small")
    ap.add_argument("--label", default=None, help="keep these cells apart from the unlabelled ones (see above)")
    a = ap.parse_args()
    archive_path, out = labelled(a.label)
    cmd = f"gentp experiment reproduce --root {a.root}"
    from gentp_cli.plan.evaluate import summarize
    folders = current_folders(a.root / "eval")
    summaries = {task: relabel(summarize(trials), a.label) for task, trials in folders.items()}
    archive = read_archive(archive_path)
    changed = merge_archive(archive, summaries, {"revision": git_revision(), "measured_at": now_iso()})
    archive_path.parent.mkdir(exist_ok=True)
    atomic_write_text(archive_path, json.dumps(archive, indent=2, sort_keys=True) + "\n")
    for task in folders:
        settings = model_settings(folders[task])
        if a.label is not None:
            settings = {f"{k.split('.', 1)[0]}-{a.label}.{k.split('.', 1)[1]}": v for k, v in settings.items()}
        for key, v in summaries[task].items():
            if key not in changed:
                continue
            preset, task_, method, objs = key.split(".")
            paper = paper_success(task_, objs, method)
            note = f"{v['trials']} trials, {v['seeds']} training seed(s); paper: " + \
                   ("none" if paper is None else f"{paper:.2f}") + f"; models: {settings.get(key, '?')}"
            record(f"success.{key}.mean", round(v["mean"], 4), "fraction", cmd, note)
            record(f"success.{key}.std", round(v["std"], 4), "fraction", cmd)
    print(f"{len(changed)} cell(s) new or changed in {archive_path.relative_to(REPO_ROOT)}")
    if archive_search_time(a.root, archive_path.parent / "search_time.json"):
        print(f"archived {a.root / 'search_time' / 'search_time.json'}")
    roots = [archive_path.parent] + [r for r in (a.root / "eval",) if r.is_dir()]
    tables = render(all_tables(load_results(roots), vs_paper=True), "markdown")
    chain = json.loads((a.root / "chain.json").read_text()) if (a.root / "chain.json").is_file() else {}
    walls = sum(s.get("wall_s", 0.0) for s in chain.get("steps", []))
    title = a.root.name + (f", {a.label}" if a.label else "")
    head = [f"## Reproduction tables ({title})", "",
            f"Written {now_iso()[:16]} at revision {git_revision()} from `{archive_path.relative_to(REPO_ROOT)}` "
            f"(each cell's revision and date are there) and `{a.root}` (steps run by the last chain "
            f"invocation: {walls / 60:.0f} min; see the issue notes for the whole run's wall time). "
            f"`[paper x]` is the paper's value for the cell.{settings_line(folders)}", ""]
    atomic_write_text(out, "\n".join(head) + tables + "\n")
    write_markdown(load())
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
