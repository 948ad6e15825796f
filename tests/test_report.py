"""`gentp report`: tables and figures from synthetic results folders in the exact format that
`gentp eval` (trials.jsonl, summary.json) and `gentp eval search-time` (search_time.json) write.
No simulator, no model: milliseconds to a few seconds."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from gentp_cli.cli import main
from gentp_cli.cli_report import register
from gentp_cli.report.paper_values import METHODS, SUCCESS
from gentp_cli.report.results import load_results, parse_summary
from gentp_cli.report.tables import mean_unseen, search_time_table, success_table

register(main)


def _trial(task, method, objs, seed, ep, success, model="ck"):
    return {"id": f"{method}|{model}|{objs}|{ep}", "task": task, "preset": "debug", "method": method,
            "train_seed": seed, "objects": objs, "episode": ep, "model": model, "found": True, "plan": [],
            "planning_s": 0.1, "nodes_expanded": 3, "model_evaluations": 2, "timed_out": False, "success": success}


def _summary(trials):
    """The summary `gentp eval` writes (the same grouping as gentp_cli.plan.evaluate.summarize)."""
    groups = {}
    for t in trials:
        groups.setdefault(f"{t['preset']}.{t['task']}.{t['method']}.{t['objects']}", {}) \
            .setdefault(t["train_seed"], []).append(t["success"])
    out = {}
    for k, seeds in sorted(groups.items()):
        rates = [sum(v) / len(v) for v in seeds.values()]
        m = sum(rates) / len(rates)
        out[k] = {"mean": m, "std": (sum((r - m) ** 2 for r in rates) / len(rates)) ** 0.5, "seeds": len(rates),
                  "trials": sum(len(v) for v in seeds.values())}
    return out


def write_eval(folder: Path, trials: list[dict]) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "trials.jsonl").write_text("".join(json.dumps(t) + "\n" for t in trials))
    (folder / "summary.json").write_text(json.dumps(_summary(trials), indent=2, sort_keys=True))
    return folder


def write_search_time(folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    res = {"pruned": {"1": {"mean_s": 0.5, "ci95_s": 0.1, "found": 2, "timed_out": 0, "n": 2, "over_limit": False},
                      "2": {"mean_s": 2.0, "ci95_s": 0.3, "found": 2, "timed_out": 0, "n": 2, "over_limit": False}},
           "bounded": {"1": {"mean_s": 0.1, "ci95_s": 0.0, "found": 2, "timed_out": 0, "n": 2, "over_limit": False},
                       "2": {"mean_s": 0.4, "ci95_s": 0.1, "found": 2, "timed_out": 0, "n": 2, "over_limit": False}},
           "planned": {"1": {"mean_s": 0.1, "ci95_s": 0.0, "found": 2, "timed_out": 0, "n": 2, "over_limit": False},
                       "2": {"mean_s": 0.3, "ci95_s": 0.1, "found": 2, "timed_out": 0, "n": 2, "over_limit": False}},
           "pixelwise": {"1": {"mean_s": 20.0, "ci95_s": 5.0, "found": 2, "timed_out": 0, "n": 2, "over_limit": False},
                         "2": {"mean_s": 1000.0, "ci95_s": 0.0, "found": 0, "timed_out": 1, "n": 1,
                               "over_limit": True}}}
    (folder / "search_time.json").write_text(json.dumps(
        {"results": res, "model": "ck", "method": "ours", "rollouts": 2, "time_limit": 1000.0,
         "revision": "x", "written_at": "2024-01-01T00:00:00+00:00"}))
    return folder


@pytest.fixture()
def results(tmp_path) -> Path:
    """Rearrangement: ours on all object sets (2 seeds x 2 trials), daf on seen only; cooking: ours seen."""
    trials = []
    for objs in ("seen", "unseen1", "unseen2", "unseen3"):
        for seed in (0, 1):
            trials += [_trial("rearrangement", "ours", objs, seed, ep, ep == 0 or seed == 0) for ep in range(2)]
    trials += [_trial("rearrangement", "daf", "seen", 0, ep, True) for ep in range(2)]
    write_eval(tmp_path / "runs" / "eval" / "rearr", trials)
    write_eval(tmp_path / "runs" / "eval" / "cook", [_trial("cooking", "ours", "seen", 0, 0, True)])
    write_search_time(tmp_path / "runs" / "search_time")
    return tmp_path / "runs"


def _run(*args):
    return CliRunner().invoke(main, ["report", *map(str, args)])


def test_parse_summary_keys():
    cells = parse_summary({"debug.cooking.ours-no-seg.unseen2": {"mean": 0.5, "std": 0.1, "seeds": 3, "trials": 90}})
    c = cells[("cooking", "ours-no-seg", "unseen2")]
    assert (c.mean, c.trials, c.preset) == (0.5, 90, "debug")


def test_success_table_layout(results):
    res = load_results([results])
    t = success_table(res, "I", "rearrangement", "R", "Switching", ("seen", "unseen1", "unseen2", "unseen3",
                                                                     "mean-unseen"))
    assert [r[0] for r in t.rows] == ["Seen", "Unseen 1", "Unseen 2", "Unseen 3", "Mean unseen"]
    assert t.columns == ["DAF w.o. pre", "DAF", "Ours w.o. seg", "Ours w.o. pre", "Ours"]
    seen = dict(zip(METHODS, t.rows[0][1]))
    assert seen["ours"] == "0.75 ± 0.25 (4)"          # seed 0: 2/2, seed 1: 1/2
    assert seen["daf"] == "1.00 ± 0.00 (2)"
    assert seen["daf-no-pre"] == "—"
    assert dict(zip(METHODS, t.rows[4][1]))["ours"] == "0.75 ± 0.25 (12)"
    assert dict(zip(METHODS, t.rows[4][1]))["daf"] == "—"
    cmds = "\n".join(t.commands)
    assert "gentp eval --task rearrangement --model <rearrangement-daf-seed0>" in cmds
    assert "--objects unseen1,unseen2,unseen3" in cmds            # daf lacks all unseen sets
    assert "--objects seen,unseen1,unseen2,unseen3" in cmds       # daf-no-pre lacks everything
    assert not any("-ours " in c or "-ours-seed" in c for c in t.commands)


def test_an_object_set_beyond_the_papers_rows_gets_a_row_of_its_own_and_no_fill_command(results):
    """Trials on a set the paper has no row for (``--objects explored``) are shown, not dropped, and a
    method without them is not asked to run them."""
    write_eval(results / "eval" / "explored", [_trial("rearrangement", "daf", "explored", 0, ep, ep == 0)
                                               for ep in range(4)])
    t = success_table(load_results([results]), "I", "rearrangement", "R", "Switching",
                      ("seen", "unseen1", "unseen2", "unseen3", "mean-unseen"))
    assert [r[0] for r in t.rows][-2:] == ["Mean unseen", "Explored (beyond the paper)"]
    assert dict(zip(METHODS, t.rows[-1][1])) == {**{m: "—" for m in METHODS}, "daf": "0.25 ± 0.00 (4)"}
    assert not any("explored" in c for c in t.commands)


def test_the_success_archive_keeps_cells_no_run_on_disk_backs_and_takes_larger_ones(results, tmp_path):
    """benchmarks/success_bench.py: a cell lost with runs/ stays in the committed archive; a cell on disk
    with at least as many trials replaces it; the tables read both."""
    import sys
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    from benchmarks.success_bench import merge_archive
    old = {"debug.rearrangement.daf-no-pre.seen": {"mean": 0.3, "std": 0.0, "trials": 10, "seeds": 1},
           "debug.rearrangement.ours.seen": {"mean": 0.1, "std": 0.0, "trials": 30, "seeds": 3},
           "debug.rearrangement.daf.seen": {"mean": 0.2, "std": 0.0, "trials": 2, "seeds": 1}}
    archive = json.loads(json.dumps(old))
    disk = {"rearr": _summary([_trial("rearrangement", "ours", "seen", 0, ep, True) for ep in range(4)]
                              + [_trial("rearrangement", "daf", "seen", 0, ep, True) for ep in range(2)])}
    changed = merge_archive(archive, disk, {"revision": "abc"})
    assert changed == ["debug.rearrangement.daf.seen"]           # ours: 4 trials < the archived 30
    assert archive["debug.rearrangement.ours.seen"] == old["debug.rearrangement.ours.seen"]
    assert archive["debug.rearrangement.daf.seen"]["mean"] == 1.0 and archive["debug.rearrangement.daf.seen"]["revision"] == "abc"
    assert archive["debug.rearrangement.daf-no-pre.seen"]["mean"] == 0.3
    assert merge_archive(archive, disk, {"revision": "def"}) == []            # the same cells again
    assert archive["debug.rearrangement.daf.seen"]["revision"] == "abc"      # keep when they were measured
    (tmp_path / "archive").mkdir()
    (tmp_path / "archive" / "summary.json").write_text(json.dumps(archive))
    res = load_results([tmp_path / "archive", results / "eval"])
    assert res.cells[("rearrangement", "daf-no-pre", "seen")].mean == 0.3       # from the archive only
    assert res.cells[("rearrangement", "ours", "seen")].trials == 30            # the archive's, more trials
    assert res.cells[("rearrangement", "ours", "unseen1")].trials == 4          # on disk only


def test_a_subset_models_trials_make_no_archived_cell_and_get_fig6_keys(tmp_path, monkeypatch):
    """benchmarks/success_bench.py: the trials of a Fig. 6 model (100 trajectories per layout) in
    another folder neither replace nor pool with the full-data model's cell, as in `gentp report
    tables`; they are recorded under fig6.<preset>-<label>.<task>.<method>.p<n>.<objects>.success."""
    import sys
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    import benchmarks.success_bench as sb
    recorded = {}
    monkeypatch.setattr(sb, "record", lambda key, value, *a, **k: recorded.__setitem__(key, value))
    monkeypatch.setattr(sb, "labelled", lambda label: (tmp_path / "summary.json", tmp_path / "tables.md"))
    monkeypatch.setattr(sb, "REPO_ROOT", tmp_path)
    full = [dict(_trial("cooking", "ours", "seen", 0, ep, ep < 3), per_layout=0) for ep in range(4)]
    subset = [dict(_trial("cooking", "ours", "seen", s, ep, s == 1, model=f"m{s}"), per_layout=100)
              for s in (0, 1) for ep in range(3)]
    folders = {"cooking-fig6": subset, "cooking": full}
    sb.update_label("x", folders, "cmd")
    archive = json.loads((tmp_path / "summary.json").read_text())
    assert set(archive) == {"debug-x.cooking.ours.seen"}
    assert archive["debug-x.cooking.ours.seen"]["mean"] == 0.75 and archive["debug-x.cooking.ours.seen"]["trials"] == 4
    assert sb.record_fig6("x", folders, "cmd") == ["fig6.debug-x.cooking.ours.p100.seen.success"]
    assert recorded["fig6.debug-x.cooking.ours.p100.seen.success"] == 0.5      # seeds 0.0 and 1.0


def test_the_trial_archive_keeps_tasks_and_groups_no_run_on_disk_backs(tmp_path):
    """benchmarks/success_bench.py archives trials (gzipped JSON lines) for the claims: a task not on
    disk keeps its trials; a (method, object set, seed) group on disk replaces the archived one when
    it has at least as many trials, else the archived group stays."""
    import sys
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    from benchmarks.success_bench import archive_trials, read_trials_gz
    first = {"cooking": [_trial("cooking", "ours", "seen", 0, ep, False) for ep in range(4)]
             + [_trial("cooking", "daf", "seen", 0, ep, False) for ep in range(2)],
             "cleaning": [_trial("cleaning", "ours", "seen", 0, ep, True) for ep in range(3)]}
    path = tmp_path / "reproduce-x" / "summary.json"
    assert len(archive_trials(path, first)[0]) == 9
    again = {"cooking": [_trial("cooking", "ours", "seen", 0, ep, True) for ep in range(2)]
             + [_trial("cooking", "daf", "seen", 0, ep, True) for ep in range(3)]}
    every, merged = archive_trials(path, again)
    assert set(merged) == {"cooking"} and len(merged["cooking"]) == 7
    by = {(t["task"], t["method"]): [] for t in every}
    for t in every:
        by[(t["task"], t["method"])].append(t["success"])
    assert by == {("cleaning", "ours"): [True] * 3, ("cooking", "ours"): [False] * 4,   # 2 < the archived 4
                  ("cooking", "daf"): [True] * 3}
    stored = read_trials_gz(tmp_path / "reproduce-x" / "trials" / "cooking.jsonl.gz")
    assert sorted((t["method"], t["episode"]) for t in stored) == [("daf", 0), ("daf", 1), ("daf", 2)] + \
        [("ours", ep) for ep in range(4)]
    before = (tmp_path / "reproduce-x" / "trials" / "cooking.jsonl.gz").read_bytes()
    archive_trials(path, again)
    assert (tmp_path / "reproduce-x" / "trials" / "cooking.jsonl.gz").read_bytes() == before   # stable bytes


def test_a_seed_on_disk_alone_adds_to_the_archived_seeds_of_its_cell(tmp_path, monkeypatch):
    """benchmarks/success_bench.py in a new checkout: runs/ holds only training seed 2 of a cell whose
    seeds 0 and 1 are archived; the cell is recomputed from all three seeds' trials, never replaced
    by seed 2's alone."""
    import sys
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    import benchmarks.success_bench as sb
    monkeypatch.setattr(sb, "record", lambda *a, **k: None)
    monkeypatch.setattr(sb, "labelled", lambda label: (tmp_path / "a" / "summary.json", tmp_path / "tables.md"))
    monkeypatch.setattr(sb, "REPO_ROOT", tmp_path)
    path = tmp_path / "a" / "summary.json"
    before = {"rearr": [_trial("rearrangement", "ours", "seen", s, ep, s == 0, model=f"m{s}")
                        for s in (0, 1) for ep in range(3)]}
    sb.update_label("x", sb.archive_trials(path, before)[1], "cmd")
    disk = {"rearr": [_trial("rearrangement", "ours", "seen", 2, ep, True, model="m2") for ep in range(3)]}
    sb.update_label("x", sb.archive_trials(path, disk)[1], "cmd")
    cell = json.loads(path.read_text())["debug-x.rearrangement.ours.seen"]
    assert cell["seeds"] == 3 and cell["trials"] == 9 and abs(cell["mean"] - 2 / 3) < 1e-9


def test_success_cells_of_other_eval_settings_get_their_own_archive_and_keys():
    """benchmarks/success_bench.py: trials that ran with --reground / --effects / --replan never
    replace or mix with the archived cells of the plain eval: they are split off by the label of their
    settings, whose keys, archive and tables are their own."""
    import sys
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    from benchmarks.success_bench import ARCHIVE, OUT, labelled, relabel, settings_label, split_by_label
    plain = {"partial": True, "reground": False, "sampler": {"effects": False}}
    both = {"partial": True, "reground": True, "sampler": {"effects": True}}
    old = {"partial": True, "sampler": {}}                       # recorded before either setting existed
    assert settings_label(plain) is None and settings_label(old) is None
    assert settings_label(both) == "reground-effects"
    assert settings_label({"replan": True, "sampler": {"effects": True}}) == "effects-replan"
    chain = {"partial": True, "reground": True, "retries": 1, "sampler": {"effects": True, "target_pairs": True}}
    assert settings_label(chain) == "reground-effects-target-pairs-retries"      # the small preset's, sessions 32-42
    held = {**chain, "sampler": {**chain["sampler"], "held_pairs": True}}
    assert settings_label(held) == "reground-effects-target-pairs-held-pairs-retries"   # since session 43
    hand = {**held, "sampler": {**held["sampler"], "hand_state": True}}
    assert settings_label(hand) == "reground-effects-target-pairs-held-pairs-retries-hand-state"
    full = {**hand, "sampler": {**hand["sampler"], "hand_full": True}}           # the presets', since session 51
    assert settings_label(full) == "reground-effects-target-pairs-held-pairs-retries-hand-state-hand-full"
    assert settings_label({**both, "retries": 0, "sampler": {"effects": True, "target_pairs": False}}) == "reground-effects"
    split = split_by_label({"cooking": [plain, both, old]})
    assert split == {None: {"cooking": [plain, old]}, "reground-effects": {"cooking": [both]}}
    assert labelled(None) == (ARCHIVE, OUT)
    archive, tables = labelled("reground-effects")
    assert archive.parent != ARCHIVE.parent and tables.name == "RESULTS.reground-effects.md"
    cell = {"mean": 0.5, "std": 0.0, "trials": 10, "seeds": 1}
    assert relabel({"small.cooking.ours.seen": cell}, "reground-effects") == \
        {"small-reground-effects.cooking.ours.seen": cell}
    assert relabel({"small.cooking.ours.seen": cell}, None) == {"small.cooking.ours.seen": cell}


def test_cell_pooling_two_models_of_one_seed_is_marked(tmp_path):
    """One method and seed trained twice (other data) and evaluated into one folder: the cell says so."""
    folder = write_eval(tmp_path / "mixed", [_trial("cleaning", "ours", "seen", 0, 0, True, model="runs/a"),
                                             _trial("cleaning", "ours", "seen", 0, 1, False, model="runs/b")])
    t = success_table(load_results([folder]), "II", "cleaning", "C", "Cleaning", ("seen",))
    assert dict(zip(METHODS, t.rows[0][1]))["ours"] == "0.50 ± 0.00 (2)*"
    assert any("pools the trials of several model folders" in n for n in t.notes)


def test_mean_unseen_needs_all_three(results):
    res = load_results([results])
    assert mean_unseen(res.cells, "rearrangement", "ours").mean == pytest.approx(0.75)
    del res.cells[("rearrangement", "ours", "unseen2")]
    assert mean_unseen(res.cells, "rearrangement", "ours") is None


def test_search_time_table(results):
    t = search_time_table(load_results([results]), vs_paper=True)
    pix, ours = t.rows[0][1], t.rows[1][1]
    assert pix[0] == "20.0 ± 5.0 [paper 23.9 ± 6.0]" and pix[1].startswith(">1000 [paper >1000]")
    assert ours[1] == "2.0 ± 0.3 [paper 2.6 ± 0.2]" and ours[2].startswith("—")
    assert t.rows[2][0].startswith("Ours + merge + bound") and t.rows[2][1][1] == "0.4 ± 0.1 [paper —]"
    assert "as the presets plan" in t.rows[3][0] and t.rows[3][1][1] == "0.3 ± 0.1 [paper —]"
    assert t.commands and "gentp eval search-time" in t.commands[0] and "--steps 3,4,5" in t.commands[0]


def test_tables_markdown_cli(results):
    r = _run("tables", "--results", results)
    assert r.exit_code == 0, r.output
    for title in ("Table I:", "Table II:", "Table III:", "Table IV:"):
        assert title in r.output
    assert "| Switching | DAF w.o. pre | DAF | Ours w.o. seg | Ours w.o. pre | Ours |" in r.output
    assert "gentp eval --task cleaning --model <rearrangement-ours-seed0>" in r.output   # cleaning uses rearr models
    assert "gentp eval --task cooking" in r.output and "```sh" in r.output


def test_tables_vs_paper(results):
    r = _run("tables", "--results", results, "--vs-paper")
    assert r.exit_code == 0, r.output
    assert f"0.75 ± 0.25 (4) [paper {SUCCESS['rearrangement']['seen'][4]:.2f}]" in r.output
    assert "— [paper 0.16]" in r.output                            # cleaning, DAF w.o. pre


def test_tables_latex_and_csv(results, tmp_path):
    out = tmp_path / "t.tex"
    r = _run("tables", "--results", results, "--format", "latex", "--out", out)
    assert r.exit_code == 0, r.output
    tex = out.read_text()
    assert tex.count(r"\begin{tabular}") == 4 and r"0.75 $\pm$ 0.25 (4)" in tex and "% fill: gentp eval" in tex
    r = _run("tables", "--results", results, "--format", "csv")
    assert r.exit_code == 0, r.output
    lines = r.output.splitlines()
    assert lines[0] == "table,Switching,DAF w.o. pre,DAF,Ours w.o. seg,Ours w.o. pre,Ours"
    assert "I,Seen,—,1.00 ± 0.00 (2),—,—,0.75 ± 0.25 (4)" in lines
    rows = list(csv.reader(lines))
    assert any(row[:2] == ["I", "fill"] and row[2].startswith("gentp eval --task rearrangement") for row in rows)


def test_figures_written(results, tmp_path):
    out = tmp_path / "figs"
    r = _run("figures", "--results", results, "--out", out)
    assert r.exit_code == 0, r.output
    assert "skipped Fig. 6" in r.output and "--per-layout" in r.output
    for name in ("search_time.png", "search_time.svg"):
        assert (out / name).stat().st_size > 1000


def test_fig6_from_checkpoint_per_layout(tmp_path):
    trials = []
    for n, rate in ((20, 0), (0, 1)):
        ck = tmp_path / f"ck{n}"
        ck.mkdir()
        (ck / "config.json").write_text(json.dumps({"train": {"per_layout": n}}))
        trials += [_trial("cooking", "ours", "seen", 0, ep, bool(rate), model=str(ck)) for ep in range(2)]
    write_eval(tmp_path / "ev", trials)
    # Table III is of the full-data model only: the subset's trials are Fig. 6's
    assert load_results([tmp_path / "ev"]).cells[("cooking", "ours", "seen")].mean == 1.0
    r = _run("figures", "--results", tmp_path / "ev", "--out", tmp_path / "figs")
    assert r.exit_code == 0, r.output
    assert (tmp_path / "figs" / "fig6_layouts.png").stat().st_size > 1000
    assert (tmp_path / "figs" / "fig6_layouts.svg").stat().st_size > 1000
    assert "skipped the search-time plot" in r.output and "gentp eval search-time" in r.output


@pytest.mark.parametrize("cmd", ["tables", "claims", "figures", "breakdown"])
def test_bad_results_one_line_exit_2(tmp_path, cmd):
    r = CliRunner().invoke(main, ["report", cmd, "--results", str(tmp_path / "nope")])
    assert r.exit_code == 2 and "does not exist" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    (tmp_path / "empty").mkdir()
    r = CliRunner().invoke(main, ["report", cmd, "--results", str(tmp_path / "empty")])
    assert r.exit_code == 2 and "no results under" in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_breakdown_splits_success_by_instance_and_layout(tmp_path):
    """Cooking: the egg fails for both methods, the apple succeeds; cells are successes/trials
    (plans found), every seed pooled, methods in the paper's column order, a Fig. 6 subset model in
    its own column; trials that say nothing of their instances (explored objects, older runs) count
    in a 'not recorded' row, and a split no trial records has no table."""
    def tr(method, ep, food, layout, success, seed=0, per=0):
        t = _trial("cooking", method, "unseen2", seed, ep, success)
        t.update({"instances": {"food": food, "bowl": "bowl_17", "pan": "pan_0"}, "layout": layout,
                  "found": success, "per_layout": per})
        return t
    trials = [tr("ours", 0, "food_egg_01", "l1", False), tr("ours", 1, "food_apple_02", "l2", True),
              tr("ours", 0, "food_egg_01", "l1", False, seed=1), tr("daf", 0, "food_egg_01", "l1", False),
              tr("daf", 1, "food_apple_02", "l2", True), tr("ours", 1, "food_apple_02", "l2", True, per=100)]
    old = _trial("cooking", "ours", "explored", 0, 0, True)           # no instances, not a library set
    write_eval(tmp_path / "ev", trials + [old])
    r = _run("breakdown", "--results", tmp_path / "ev")
    assert r.exit_code == 0, r.output
    text = r.output
    assert "### Table III.food: Cooking, success by food instance" in text
    assert "| Objects · food instance | DAF | Ours | Ours (per 100) |" in text
    assert "| unseen2 · food_egg_01 | 0/1 (0) | 0/2 (0) | — |" in text
    assert "| unseen2 · food_apple_02 | 1/1 (1) | 1/1 (1) | 1/1 (1) |" in text
    assert "### Table III.layout: Cooking, success by layout" in text and "| unseen2 · l1 | 0/1 (0) | 0/2 (0) | — |" in text
    assert "### Table III.pan:" in text and "| explored · not recorded | — | 1/1 (1) | — |" in text
    r = _run("breakdown", "--results", tmp_path / "ev", "--by", "layout", "--format", "csv")
    assert r.exit_code == 0 and "food instance" not in r.output and "III.layout,unseen2 · l2,1/1 (1),1/1 (1),1/1 (1)" in r.output
    write_eval(tmp_path / "old", [old])
    r = _run("breakdown", "--results", tmp_path / "old", "--by", "layout")
    assert r.exit_code == 2 and "record neither their instances nor their layout" in r.stderr
    r = _run("breakdown", "--results", tmp_path / "ev", "--by", "fruit")
    assert r.exit_code == 2 and "unknown --by 'fruit'; valid: bowl, food, pan, layout" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def _claims_results(tmp_path) -> Path:
    """Rearrangement, Seen, 10 episodes: Ours succeeds in 9, Ours w.o. seg in 1 (episode 0, both);
    Cooking, Seen: DAF succeeds in 8 of episodes 0-9, Ours in none; Ours also ran episodes 10-11,
    which DAF did not."""
    trials = [_trial("rearrangement", "ours", "seen", 0, ep, ep < 9) for ep in range(10)]
    trials += [_trial("rearrangement", "ours-no-seg", "seen", 0, ep, ep == 0) for ep in range(10)]
    trials += [_trial("cooking", "ours", "seen", 0, ep, ep >= 10) for ep in range(12)]
    trials += [_trial("cooking", "daf", "seen", 0, ep, ep < 8) for ep in range(10)]
    write_eval(tmp_path / "eval" / "claims", trials)
    return tmp_path / "eval"


def test_claims_pair_episodes_and_test_the_split(tmp_path):
    from gentp_cli.report.claims import CONTRADICTED, HOLDS, NOT_MEASURED, check_claims
    res = {r.key: r for r in check_claims(load_results([_claims_results(tmp_path)]).trials)}
    rearr = res["hybrid"].comparisons[0]
    assert (rearr.spec.task, rearr.pairs, rearr.better_only, rearr.worse_only) == ("rearrangement", 10, 8, 0)
    assert rearr.verdict(0.05) == HOLDS and abs(rearr.p - 2 / 2 ** 8) < 1e-12
    assert all(c.verdict(0.05) == NOT_MEASURED for c in res["hybrid"].comparisons[1:])
    assert res["hybrid"].verdict() == HOLDS            # pooled over what was measured
    cook = [c for c in res["grounding"].comparisons if c.spec.task == "cooking"][0]
    assert (cook.pairs, cook.better_ok, cook.worse_ok) == (10, 0, 8)     # episodes 10-11: Ours only, unpaired
    assert cook.verdict(0.05) == CONTRADICTED and res["grounding"].verdict() == CONTRADICTED
    assert rearr.verdict(0.001) != HOLDS                # 8 to 0 is p = 0.0078
    assert res["pretraining"].verdict() == NOT_MEASURED and res["sample"].verdict() == NOT_MEASURED
    assert any("--task cleaning" in c and "rearrangement-daf" in c for c in res["grounding"].commands)


def test_claims_cli_markdown_json_and_bad_input(tmp_path):
    root = _claims_results(tmp_path)
    r = _run("claims", "--results", root)
    assert r.exit_code == 0, r.output
    assert "### 1. The hybrid representation beats w.o. seg: holds (pooled; comparisons: 1 holds, 4 not measured)" \
        in r.output
    assert "### 2. Spatial grounding beats DAF on Cleaning and Cooking: contradicted (pooled; comparisons: " \
        "1 contradicted, 1 not measured)" in r.output
    assert "| Ours vs Ours w.o. seg, Rearrangement, Seen | 10 | 0.90 | 0.10 | 8 | 0 | 0.008 | 0.65 vs 0.29 | holds |" \
        in r.output
    r = _run("claims", "--results", root, "--format", "json", "--out", tmp_path / "c.json")
    assert r.exit_code == 0, r.output
    got = {c["claim"]: c for c in json.loads((tmp_path / "c.json").read_text())}
    assert got["grounding"]["verdict"] == "contradicted" and got["hybrid"]["pooled"]["better_only"] == 8
    assert got["hybrid"]["comparison_verdicts"] == {"holds": 1, "not measured": 4}
    for args, msg in ((["--alpha", "1.5"], "--alpha must lie strictly between 0 and 1"),
                      (["--out", tmp_path], "is a folder")):
        r = _run("claims", "--results", root, *args)
        assert r.exit_code == 2 and msg in r.stderr and len(r.stderr.strip().splitlines()) == 1
    write_search_time(tmp_path / "only_time")
    r = _run("claims", "--results", tmp_path / "only_time")
    assert r.exit_code == 2 and "need the trials.jsonl" in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_reports_say_how_their_trials_searched_and_split_mixed_settings(tmp_path):
    """Tables and claims name the settings beyond the paper that their trials ran with: one line when
    all agree, one per setting with its count when they do not (a mixed cell compares more than methods)."""
    from gentp_cli.report.protocol import describe, settings_notes
    paper = {"sampler": {"pixel_choice": "confidence", "observed_masks": False, "static_fixtures": False,
                         "invariants": False, "preconditions": False, "frame": False}, "merge": False,
             "time_limit": 1000.0, "retries": 0}
    ours = {"sampler": {"pixel_choice": "central", "observed_masks": True, "effects": True, "held_pairs": True},
            "merge": True,
            "time_limit": 60.0, "partial": True, "retries": 1}
    assert describe(paper) == "time limit 1000 s; beyond the paper: none"
    assert describe(ours) == ("time limit 60 s; beyond the paper: merged states, central pixels, observed masks "
                              "(Ours), --effects, --held-pairs, --partial, --retries 1")
    assert describe({}) == "settings not recorded"
    trials = [dict(_trial("rearrangement", "ours", "seen", 0, ep, True), **(ours if ep < 3 else paper))
              for ep in range(4)]
    assert settings_notes(trials) == ["search (3 of 4 trials): " + describe(ours),
                                      "search (1 of 4 trials): " + describe(paper)]
    assert settings_notes(trials[:3]) == ["search (all 3 trials): " + describe(ours)]
    write_eval(tmp_path / "eval" / "r", trials)
    r = _run("tables", "--results", tmp_path / "eval")
    assert r.exit_code == 0 and "_search (3 of 4 trials): time limit 60 s; beyond the paper: merged states" in r.output
    r = _run("claims", "--results", tmp_path / "eval")
    assert r.exit_code == 0 and "_search (1 of 4 trials): time limit 1000 s; beyond the paper: none_" in r.output
