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
them from the archive, which by then holds every cell of the root (appended to RESULTS.md by results.py). Runs nothing in the
simulator.

The trials themselves are archived too (``<archive folder>/trials/<task>.jsonl.gz``, merged the same
way: a (task, method, object set, training seed, subset) group on disk replaces the archived one when
it has at least as many trials), so the paper's claims, which pair episodes, are checked on every
task's archived trials, not only on those of the tasks the last run had on disk.

Trials that ran with eval settings beyond the archive's (``--reground``, ``--effects``, ``--replan``;
the ``small`` preset's ``--reground --effects`` from session 28 on) are kept apart, by the label of
the settings they recorded (say ``reground-effects``): their archive is
``benchmarks/reproduce-<label>/summary.json``, their keys
``success.<preset>-<label>.<task>.<method>.<objects>.{mean,std}`` and their tables
``benchmarks/RESULTS.<label>.md``, so that cells of two settings never replace or mix with each other.

    python benchmarks/success_bench.py [--root runs/reproduce-small]
    gentp report tables --results benchmarks/reproduce --results runs/reproduce-small/eval --vs-paper
"""

from __future__ import annotations

import argparse
import gzip
import json
import sys
from dataclasses import fields
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.results import HERE, load, record, write_markdown  # noqa: E402
from gentp_cli.paths import REPO_ROOT  # noqa: E402
from gentp_cli.plan.evaluate import summarize  # noqa: E402
from gentp_cli.plan.sampler_config import SamplerConfig  # noqa: E402
from gentp_cli.provenance import atomic_write_bytes, atomic_write_text, git_revision, now_iso  # noqa: E402
from gentp_cli.report.claims import check_claims  # noqa: E402
from gentp_cli.report.claims_render import claims_markdown  # noqa: E402
from gentp_cli.report.protocol import settings_notes  # noqa: E402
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
    least as many trials as the archived one and differs from it (``stamp``: revision and date added
    to it); the keys it changed, in order."""
    changed = []
    for summary in summaries.values():
        for key, v in summary.items():
            old = archive.get(key)
            if old is None or int(v.get("trials", 0)) >= int(old.get("trials", 0)):
                if old is not None and all(old.get(f) == v.get(f) for f in CELL_FIELDS):
                    continue                       # the same cell: it keeps the revision it was measured at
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


#: Eval settings beyond the paper's search whose trials are kept apart (``--partial`` is not one: every
#: archived cell of the ``small`` preset ran with it). Sampler settings are read from the trial's
#: ``sampler``, the others from the trial itself (``retries``: any count above 0).
LABELLED = ("reground", "effects", "target_pairs", "held_pairs", "replan", "retries", "hand_state", "hand_full")
SAMPLER_LABELLED = tuple(k for k in LABELLED if k in {f.name for f in fields(SamplerConfig)})


def settings_label(trial: dict) -> str | None:
    """The label of the eval settings ``trial`` ran with: the LABELLED ones it had on, joined by '-'
    (``"reground-effects"``, ``"reground-effects-target-pairs-retries"``), or None for none of them."""
    sampler = trial.get("sampler") or {}
    on = [k.replace("_", "-") for k in LABELLED
          if (sampler.get(k) if k in SAMPLER_LABELLED else trial.get(k))]
    return "-".join(on) or None


def split_by_label(folders: dict[str, list[dict]]) -> dict[str | None, dict[str, list[dict]]]:
    """label -> task folder -> the folder's trials that ran with that label's settings."""
    out: dict[str | None, dict[str, list[dict]]] = {}
    for task, trials in folders.items():
        for t in trials:
            out.setdefault(settings_label(t), {}).setdefault(task, []).append(t)
    return out


def labelled(label: str | None) -> tuple[Path, Path]:
    """(archive file, tables file) of the cells labelled ``label`` (None: the unlabelled ones)."""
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


def per_layout(t: dict, cache: dict) -> int:
    """Trajectories per layout of the trial's model (0: all of its data; read off the checkpoint
    for a trial that does not record it)."""
    from gentp_cli.report.results import trial_per_layout
    return trial_per_layout(t, cache) or 0


def update_label(label: str | None, folders: dict[str, list[dict]], cmd: str) -> Path:
    """Merge the cells of ``folders`` (trials of one label) into that label's archive and record the
    keys it changed; the archive file. A Fig. 6 subset model's trials are no table cell (as in
    ``gentp report tables``): :func:`record_fig6` records them."""
    archive_path, _ = labelled(label)
    cache: dict = {}
    summaries = {task: relabel(summarize([t for t in trials if not per_layout(t, cache)]), label)
                 for task, trials in folders.items()}
    archive = read_archive(archive_path)
    changed = merge_archive(archive, summaries, {"revision": git_revision(), "measured_at": now_iso()})
    archive_path.parent.mkdir(exist_ok=True)
    atomic_write_text(archive_path, json.dumps(archive, indent=2, sort_keys=True) + "\n")
    for task in folders:
        settings = relabel(model_settings(folders[task]), label)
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
    return archive_path


def record_fig6(label: str | None, folders: dict[str, list[dict]], cmd: str) -> list[str]:
    """Record ``fig6.<preset>[-<label>].<task>.<method>.p<n>.<objects>.success`` (mean over training
    seeds of the per-seed rate, as :func:`summarize` gives a cell) for the subset models' trials on
    disk; the keys recorded."""
    cache: dict = {}
    by_size: dict[int, list[dict]] = {}
    for trials in folders.values():
        for t in trials:
            if n := per_layout(t, cache):
                by_size.setdefault(n, []).append(t)
    keys = []
    for n, trials in sorted(by_size.items()):
        for cell, v in relabel(summarize(trials), label).items():
            preset, task, method, objs = cell.split(".")
            key = f"fig6.{preset}.{task}.{method}.p{n}.{objs}.success"
            record(key, round(v["mean"], 4), "fraction", cmd,
                   f"{v['trials']} trials, {v['seeds']} training seed(s), {n} trajectories per layout")
            keys.append(key)
    return keys


def trial_group(t: dict) -> tuple:
    """The cell and training seed a trial counts in (a subset model's trials in their own group)."""
    return (t.get("preset"), t.get("task"), t.get("method"), t.get("objects"), t.get("train_seed"),
            int(t.get("per_layout", 0) or 0))


def merge_trials(archived: list[dict], disk: list[dict]) -> list[dict]:
    """Per :func:`trial_group`, the disk's trials where they are at least as many as the archived
    ones, else the archived; sorted by group and episode (stable text for git)."""
    groups = _by_group(archived)
    for key, ts in _by_group(disk).items():
        if len(ts) >= len(groups.get(key, [])):
            groups[key] = ts
    return [t for key in sorted(groups, key=repr)
            for t in sorted(groups[key], key=lambda t: (int(t.get("episode", 0)), str(t.get("id"))))]


def _by_group(trials: list[dict]) -> dict[tuple, list[dict]]:
    out: dict[tuple, list[dict]] = {}
    for t in trials:
        out.setdefault(trial_group(t), []).append(t)
    return out


def archive_trials(archive_path: Path, folders: dict[str, list[dict]]) -> tuple[list[dict], dict[str, list[dict]]]:
    """Merge each task folder's trials into ``<archive folder>/trials/<task>.jsonl.gz``; returns every
    archived trial of the label (all tasks, those not on disk now included) and, per folder on disk,
    its merged trials (the training seeds archived but no longer on disk included)."""
    out = archive_path.parent / "trials"
    out.mkdir(parents=True, exist_ok=True)
    every, by_folder = [], {}
    for f in sorted(out.glob("*.jsonl.gz")):
        task = f.name[:-len(".jsonl.gz")]
        if task not in folders:
            every += read_trials_gz(f)
    for task, trials in sorted(folders.items()):
        f = out / f"{task}.jsonl.gz"
        merged = merge_trials(read_trials_gz(f) if f.is_file() else [], trials)
        text = "".join(json.dumps(t, sort_keys=True) + "\n" for t in merged)
        atomic_write_bytes(f, gzip.compress(text.encode(), mtime=0))
        every += merged
        by_folder[task] = merged
    return every, by_folder


def read_trials_gz(path: Path) -> list[dict]:
    """The trial records of an archived ``.jsonl.gz``."""
    return [json.loads(ln) for ln in gzip.decompress(path.read_bytes()).decode().splitlines() if ln.strip()]


def write_tables(label: str | None, archive_path: Path, root: Path, trials: list[dict]) -> None:
    """Tables I-IV of one label's archive, with a head saying where they come from, and the paper's
    claims checked on ``trials`` (the label's archived trials: the claims pair episodes, which the
    archive's cells cannot)."""
    _, out = labelled(label)
    res = load_results([archive_path.parent])
    search_time = ARCHIVE.parent / "search_time.json"
    if res.search_time is None and search_time.is_file():   # Table IV: search only, the same for every label
        res.search_time = dict(json.loads(search_time.read_text()), _source=str(search_time))
    tables = render(all_tables(res, vs_paper=True), "markdown")
    chain = json.loads((root / "chain.json").read_text()) if (root / "chain.json").is_file() else {}
    walls = sum(s.get("wall_s", 0.0) for s in chain.get("steps", []))
    flags = "--partial" + "".join(f" --{k}" for k in (k.replace("_", "-") for k in LABELLED) if k in (label or ""))
    head = [f"## Reproduction tables ({'eval with ' + flags if label else root.name})", "",
            f"Written {now_iso()[:16]} at revision {git_revision()} from `{archive_path.relative_to(REPO_ROOT)}` "
            f"(each cell's revision and date are there), last updated from `{root}` (steps run by its last "
            f"chain invocation: {walls / 60:.0f} min; see the issue notes for the whole run's wall time). "
            f"Its cells are the trials that ran with {'`' + flags + '`' if label else 'none of ' + ', '.join(f'`--{k}`' for k in LABELLED)}. "
            f"`[paper x]` is the paper's value for the cell.", ""]
    claims = claims_markdown(check_claims(trials), level=3, search=settings_notes(trials)) if trials else ""
    if claims:
        claims += (f"\n_from the archived trials `{(archive_path.parent / 'trials').relative_to(REPO_ROOT)}/*.jsonl.gz` "
                   f"(last merged from `{root / 'eval'}`)_\n")
    atomic_write_text(out, "\n".join(head) + tables + ("\n" + claims if claims else "") + "\n")
    print(f"wrote {out}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", type=Path, default=REPO_ROOT / "runs" / "reproduce-small")
    a = ap.parse_args()
    cmd = f"gentp experiment reproduce --root {a.root}"
    by_label = split_by_label(current_folders(a.root / "eval"))
    for label in sorted(by_label, key=lambda x: x or ""):
        # the cells from the merged trials: a new checkout's runs/ holding only seed 2 must not
        # replace the archived seeds 0-1 of a cell by seed 2 alone (it did, fifty-fifth session)
        trials, merged = archive_trials(labelled(label)[0], by_label[label])
        archive_path = update_label(label, merged, cmd)
        record_fig6(label, by_label[label], cmd)
        if label is None and archive_search_time(a.root):
            print(f"archived {a.root / 'search_time' / 'search_time.json'}")
        write_tables(label, archive_path, a.root, trials)    # a label with no trials here keeps its tables
    write_markdown(load())


if __name__ == "__main__":
    main()
