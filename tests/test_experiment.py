"""``gentp experiment reproduce`` and ``gentp quickstart``: the chain's steps, its manifest checks
(finished steps are skipped, foreign or damaged outputs are redone) and the quickstart end to end."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from conftest import assert_user_error, run_gentp
from gentp_cli.experiment.chain import (METHODS, ExperimentConfig, model_dir, plan_chain, preset_hyperparameters,
                                        run_chain)
from gentp_cli.experiment.quickstart import quickstart_config
from gentp_cli.experiment.steps import Step, is_done, is_stale
from gentp_cli.plan.evaluate import EvalConfig, current_trials, trial_jobs
from gentp_cli.provenance import sha256_file


def _cfg(root: Path, **kw) -> ExperimentConfig:
    return ExperimentConfig("small", root, **kw)


# ---------------------------------------------------------------------------------- the plan
def test_chain_covers_the_protocol(tmp_path):
    steps = plan_chain(_cfg(tmp_path, trials=10))
    names = [s.name for s in steps]
    trains = [s for s in steps if s.args[:2] == ("train", "transition")]
    # 5 methods x 1 seed x 2 training tasks (cleaning is planned with the rearrangement models)
    assert len(trains) == 10
    assert {s.expect["task"] for s in trains} == {"rearrangement", "cooking"}
    evals = [s for s in steps if s.kind == "eval"]
    assert [s.args[2] for s in evals] == ["rearrangement", "cleaning", "cooking"]
    # every eval expects 5 models x 4 object sets x 10 trials, but Cleaning (Table II: Seen only)
    assert [len(s.expect["ids"]) for s in evals] == [5 * 4 * 10, 5 * 1 * 10, 5 * 4 * 10]
    assert evals[1].args[evals[1].args.index("--objects") + 1] == "seen"
    # data before training before eval before search time before report
    order = [s.kind for s in steps]
    assert order.index("data") < order.index("model") < order.index("eval") < order.index("search_time") \
        < order.index("report")
    assert names[0].startswith("assets")


def test_chain_runs_seed_by_seed_and_evaluates_a_task_as_soon_as_its_models_are_trained(tmp_path):
    """A multi-seed run fills whole tables one seed at a time: seed s's Rearrangement and Cleaning
    evals follow its Rearrangement models, before its Cooking models and before seed s+1 starts; each
    eval expects only that seed's trials, in the task's one results folder."""
    steps = plan_chain(_cfg(tmp_path, seeds=(0, 1), trials=10))
    at = {s.name: i for i, s in enumerate(steps)}
    names = list(at)

    def first(prefix):
        return next(i for i, n in enumerate(names) if n.startswith(prefix))
    for seed in (0, 1):
        rearr = [at[f"train: {m} on rearrangement (seed {seed})"] for m in METHODS]
        cook = [at[f"train: {m} on cooking (seed {seed})"] for m in METHODS]
        ev = {t: first(f"eval: {t} (seed {seed})") for t in ("rearrangement", "cleaning", "cooking")}
        assert max(rearr) < ev["rearrangement"] < ev["cleaning"] < min(cook) <= max(cook) < ev["cooking"]
        step = steps[ev["cooking"]]
        assert step.out == tmp_path / "eval" / "cooking" and len(step.expect["ids"]) == 5 * 4 * 10
        assert all(f"-s{seed}" in a for a in step.args if "/train/" in a)
    assert first("eval: cooking (seed 0)") < first("train: representation hybrid (seed 1)")
    # each task's exploration data once, right before the first models trained on it: Rearrangement's
    # table does not wait for Cooking's data
    explore = {t: [i for i, n in enumerate(names) if n == f"data: exploration ({t})"] for t in ("rearrangement", "cooking")}
    assert [len(v) for v in explore.values()] == [1, 1]
    assert first("train: representation") < explore["rearrangement"][0] < first("train: ours on rearrangement (seed 0)")
    assert first("eval: cleaning (seed 0)") < explore["cooking"][0] < first("train: ours on cooking (seed 0)")


def test_w_o_pre_baselines_alone_need_no_pretraining_frames(tmp_path):
    """The w.o. pre baselines train their encoders on the exploration frames: a chain of only them
    generates no pretraining dataset (~40 min at the small preset) and trains no representation,
    while any method that starts from a representation brings both back."""
    def data_outs(methods):
        steps = plan_chain(_cfg(tmp_path, methods=methods, tasks=("rearrangement",)))
        return ({s.out.name for s in steps if s.kind == "data"},
                [s.name for s in steps if s.name.startswith("train: representation")])
    assert data_outs(("daf-no-pre", "ours-no-pre")) == ({"explore-rearrangement"}, [])
    outs, reps = data_outs(("ours-no-pre", "ours-no-seg"))
    assert outs == {"pretrain", "pretrain-unseen1", "explore-rearrangement"}
    assert reps == ["train: representation no-seg (seed 0)"]


def test_fig6_sizes_train_every_method_on_cooking_subsets_and_evaluate_them_on_seen(tmp_path):
    steps = plan_chain(_cfg(tmp_path, methods=("ours", "daf"), fig6=(100, 200), trials=10))
    subsets = [s for s in steps if "--per-layout" in s.args]
    assert [(s.expect["method"], s.expect["per_layout"]) for s in subsets] == \
        [("ours", 100), ("daf", 100), ("ours", 200), ("daf", 200)]
    assert all(s.expect["task"] == "cooking" and s.args[s.args.index("--per-layout") + 1] == str(s.expect["per_layout"])
               for s in subsets)
    assert subsets[0].out == model_dir(_cfg(tmp_path), "cooking", "ours", 0, 100) != model_dir(_cfg(tmp_path),
                                                                                               "cooking", "ours", 0)
    fig6 = [s for s in steps if s.kind == "eval" and s.out.name == "cooking-fig6"]
    assert len(fig6) == 1 and fig6[0].args[fig6[0].args.index("--objects") + 1] == "seen"
    assert len(fig6[0].expect["ids"]) == 4 * 10 and all(str(s.out) in fig6[0].args for s in subsets)
    order = [s.out for s in steps]
    assert max(order.index(s.out) for s in subsets) < order.index(fig6[0].out)
    assert not [s for s in plan_chain(_cfg(tmp_path, tasks=("rearrangement",), fig6=(100,))) if "--per-layout" in s.args]
    assert not [s for s in plan_chain(_cfg(tmp_path)) if "--per-layout" in s.args]      # off by default


def test_partial_eval_is_passed_on_and_recorded_so_a_change_reruns_the_eval(tmp_path):
    for partial in (True, False):
        ev = next(s for s in plan_chain(_cfg(tmp_path, partial=partial)) if s.kind == "eval")
        assert ("--partial" in ev.args) is partial
        assert ev.expect["settings"]["partial"] is partial


def test_reground_effects_and_target_pairs_evals_are_passed_on_and_are_settings_of_their_own(tmp_path):
    from gentp_cli.plan.evaluate import same_settings
    plain = next(s for s in plan_chain(_cfg(tmp_path)) if s.kind == "eval")     # the dataclass default: off
    assert "--reground" not in plain.args and "--effects" not in plain.args
    assert "--target-pairs" not in plain.args and "--held-pairs" not in plain.args and "--hand-state" not in plain.args
    assert "--hand-full" not in plain.args
    for kw, flag in (({"reground": True}, "--reground"), ({"effects": True}, "--effects"),
                     ({"target_pairs": True}, "--target-pairs"), ({"held_pairs": True}, "--held-pairs"),
                     ({"hand_state": True}, "--hand-state"), ({"hand_full": True}, "--hand-full")):
        ev = next(s for s in plan_chain(_cfg(tmp_path, **kw)) if s.kind == "eval")
        assert flag in ev.args
        trial = {**ev.expect["settings"], "narrow": True}
        assert same_settings(trial, ev.expect["settings"]) and not same_settings(trial, plain.expect["settings"])
    from gentp_cli.experiment.chain import EXPERIMENT_PRESETS
    on = ("reground", "effects", "target_pairs", "held_pairs", "hand_state", "hand_full")
    assert all(EXPERIMENT_PRESETS[p][k] for p in ("debug", "small") for k in on)
    assert not any(EXPERIMENT_PRESETS["paper"][k] for k in on)
    old = {**plain.expect["settings"], "sampler": {k: v for k, v in plain.expect["settings"]["sampler"].items()
                                                   if k != "held_pairs"}}          # a trial from before the field
    assert same_settings(old, plain.expect["settings"])


def test_retries_eval_is_passed_on_and_is_a_setting_of_its_own(tmp_path):
    from gentp_cli.experiment.chain import EXPERIMENT_PRESETS
    from gentp_cli.plan.evaluate import same_settings
    plain = next(s for s in plan_chain(_cfg(tmp_path)) if s.kind == "eval")     # the dataclass default: 0
    ev = next(s for s in plan_chain(_cfg(tmp_path, retries=2)) if s.kind == "eval")
    assert "--retries" not in plain.args and ev.args[ev.args.index("--retries") + 1] == "2"
    trial = {**ev.expect["settings"], "narrow": True}
    assert same_settings(trial, ev.expect["settings"]) and not same_settings(trial, plain.expect["settings"])
    old = {k: v for k, v in plain.expect["settings"].items() if k != "retries"}  # a trial from before retries
    assert same_settings(old, plain.expect["settings"]) and not same_settings(old, ev.expect["settings"])
    assert [EXPERIMENT_PRESETS[p]["retries"] for p in ("debug", "small", "paper")] == [1, 1, 0]


def test_predicted_masks_for_the_paper_preset_are_passed_on_and_are_a_setting_of_their_own(tmp_path):
    from gentp_cli.experiment.chain import EXPERIMENT_PRESETS
    from gentp_cli.plan.evaluate import same_settings
    paper = next(s for s in plan_chain(_cfg(tmp_path)) if s.kind == "eval")     # the dataclass default: f_seg
    small = next(s for s in plan_chain(_cfg(tmp_path, observed_masks=True)) if s.kind == "eval")
    assert "--predicted-masks" in paper.args and "--predicted-masks" not in small.args
    assert paper.expect["settings"]["sampler"]["observed_masks"] is False
    trial = {**small.expect["settings"], "narrow": True}
    assert same_settings(trial, small.expect["settings"]) and not same_settings(trial, paper.expect["settings"])
    assert [EXPERIMENT_PRESETS[p]["observed_masks"] for p in ("debug", "small", "paper")] == [True, True, False]


def test_eval_step_expects_the_ids_gentp_eval_writes_under_a_relative_root(tmp_path, monkeypatch):
    """gentp eval names a model by its absolute folder; a chain rooted at a relative path must
    expect those ids, or its eval step would never count as done."""
    monkeypatch.chdir(tmp_path)
    ev = next(s for s in plan_chain(_cfg(Path("rel"))) if s.kind == "eval")
    method, folder, objects, episode = ev.expect["ids"][0].split("|")
    assert Path(folder) == (tmp_path / "rel" / "train" / f"rearrangement-{method}-s0").resolve()


@pytest.mark.parametrize("kw", [{"methods": ("daf",)}, {"search_time": False}])
def test_report_keeps_an_earlier_search_time_when_this_run_does_not_time(tmp_path, kw):
    """A chain run for other methods, or with --no-search-time, rewrites the report; Table IV's search
    times stay in it (tables and the search-time figure)."""
    def report_args() -> list[list[str]]:
        return [[str(a) for a in s.args] for s in plan_chain(_cfg(tmp_path, **kw))
                if s.kind == "report" and "claims" not in s.args and "breakdown" not in s.args]
    assert all(str(tmp_path / "search_time") not in args for args in report_args())
    (tmp_path / "search_time").mkdir()
    (tmp_path / "search_time" / "search_time.json").write_text("{}")
    assert len(report_args()) == 2 and all(str(tmp_path / "search_time") in args for args in report_args())


def test_chain_rejects_unknown_names(tmp_path):
    from gentp_cli.errors import UserError
    with pytest.raises(UserError, match="valid: seen, unseen1"):
        plan_chain(_cfg(tmp_path, objects=("unseen9",)))
    with pytest.raises(UserError, match="methods: ours"):
        plan_chain(_cfg(tmp_path, methods=("ours", "magic")))


# ------------------------------------------------------------------------------ done checks
def _data(out: Path, preset: str, complete: bool = True) -> None:
    (out / "train").mkdir(parents=True)
    (out / "train" / "shard_00000.h5").write_bytes(b"x" * 10)
    (out / "manifest.json").write_text(json.dumps({
        "kind": "explore", "preset": preset, "complete": complete, "config": {"task": "cooking"},
        "shards": [{"file": "train/shard_00000.h5", "bytes": 10}]}))


def test_data_step_done_only_when_manifest_matches(tmp_path):
    step = Step("d", "data", ("gen-data",), tmp_path / "a", {"kind": "explore", "preset": "small", "task": "cooking"})
    assert not is_done(step)                                   # nothing there
    _data(tmp_path / "a", "small")
    assert is_done(step)
    other = Step("d", "data", ("gen-data",), tmp_path / "b", dict(step.expect))
    _data(tmp_path / "b", "debug")                            # another preset's data
    assert not is_done(other)
    torn = Step("d", "data", ("gen-data",), tmp_path / "c", dict(step.expect))
    _data(tmp_path / "c", "small", complete=False)           # a killed run
    assert not is_done(torn)
    (tmp_path / "a" / "train" / "shard_00000.h5").write_bytes(b"x" * 9)   # a truncated shard
    assert not is_done(step)


def test_held_tilt_data_is_a_step_of_its_own_and_old_data_counts_as_untilted(tmp_path):
    """--held-tilt reaches every gen-data step; a manifest written before the option is the hand
    pointing down (done for a chain without a tilt, not done for one with it)."""
    steps = plan_chain(_cfg(tmp_path, tasks=("cooking",), methods=("ours",), search_time=False, held_tilt=1.2))
    data = [s for s in steps if s.kind == "data"]
    assert data and all(s.args[s.args.index("--held-tilt") + 1] == "1.2" for s in data)
    _data(tmp_path / "old", "small")                          # no held_tilt in its config
    expect = {"kind": "explore", "preset": "small", "task": "cooking"}
    assert is_done(Step("d", "data", ("gen-data",), tmp_path / "old", {**expect, "held_tilt": 0.0}))
    assert not is_done(Step("d", "data", ("gen-data",), tmp_path / "old", {**expect, "held_tilt": 1.2}))


def test_pretraining_frames_of_other_scene_settings_are_stale_and_old_ones_had_no_roof(tmp_path):
    """The chain's pretraining step expects the preset's whole scene config: frames written before
    --p-roof (nothing on the microwave's roof) are set aside and regenerated, the preset's are done."""
    from gentp_cli.experiment.chain import pretrain_data_config
    steps = plan_chain(_cfg(tmp_path, tasks=("cooking",), methods=("ours",), search_time=False))
    step = next(s for s in steps if s.kind == "data" and s.out.name == "pretrain")
    cfg = pretrain_data_config("small")
    for name, config in (("now", cfg), ("old", {k: v for k, v in cfg.items() if k != "p_roof"})):
        out = step.out.with_name(name)
        (out / "train").mkdir(parents=True)
        (out / "train" / "shard_00000.h5").write_bytes(b"x" * 10)
        (out / "manifest.json").write_text(json.dumps({"kind": "pretrain", "preset": "small", "complete": True,
                                                       "config": config,
                                                       "shards": [{"file": "train/shard_00000.h5", "bytes": 10}]}))
    now, old = (Step(step.name, "data", step.args, step.out.with_name(n), step.expect) for n in ("now", "old"))
    assert cfg["p_roof"] > 0 and is_done(now) and not is_stale(now)
    assert not is_done(old) and is_stale(old)


def test_model_step_checks_checksums_and_config(tmp_path):
    out = tmp_path / "m"
    out.mkdir()
    (out / "model.safetensors").write_bytes(b"weights")
    (out / "config.json").write_text(json.dumps({"kind": "transition", "method": "ours", "preset": "small",
                                                 "task": "cooking", "train": {"seed": 0}}))
    files = {n: sha256_file(out / n) for n in ("model.safetensors", "config.json")}
    (out / "manifest.json").write_text(json.dumps({"files": files}))
    expect = {"kind": "transition", "method": "ours", "preset": "small", "seed": 0, "task": "cooking"}
    assert is_done(Step("t", "model", (), out, expect))
    assert not is_done(Step("t", "model", (), out, {**expect, "seed": 1}))
    (out / "model.safetensors").write_bytes(b"weightz")
    assert not is_done(Step("t", "model", (), out, expect))


def _model(out: Path, train: dict, kind: str = "transition") -> dict:
    out.mkdir(parents=True)
    (out / "model.safetensors").write_bytes(b"weights")
    (out / "config.json").write_text(json.dumps({"kind": kind, "method": "ours", "preset": "small",
                                                 "task": "cooking", "train": train}))
    files = {n: sha256_file(out / n) for n in ("model.safetensors", "config.json")}
    (out / "manifest.json").write_text(json.dumps({"files": files}))
    return files


def test_a_model_of_older_preset_settings_is_set_aside_and_retrained(tmp_path):
    hp = preset_hyperparameters("transition", "small")
    assert "lr" in hp and "change_weight" in hp and "threads" not in hp
    expect = {**hp, "kind": "transition", "method": "ours", "preset": "small", "seed": 0, "task": "cooking"}
    _model(tmp_path / "new", {**hp, "seed": 0, "threads": 1})
    assert is_done(Step("t", "model", (), tmp_path / "new", expect))      # run-only fields do not matter
    _model(tmp_path / "before", {**{k: v for k, v in hp.items() if k not in ("false_changes", "grad_clip")},
                                 "seed": 0})
    assert is_done(Step("t", "model", (), tmp_path / "before", expect))   # trained before the fields existed
    rep_hp = preset_hyperparameters("pretrain", "small")
    assert rep_hp["grad_clip"] == 0.0
    _model(tmp_path / "rep", {k: v for k, v in rep_hp.items() if k != "grad_clip"}, "representation")
    assert is_done(Step("t", "model", (), tmp_path / "rep", {**rep_hp, "kind": "representation"}))
    assert not is_done(Step("t", "model", (), tmp_path / "rep", {**rep_hp, "kind": "representation",
                                                                  "grad_clip": 1.0}))
    old = tmp_path / "old"
    _model(old, {**hp, "seed": 0, "lr": hp["lr"] * 2})                    # the preset has changed since
    step = Step("t", "model", ("no-such-command", "--out", str(old)), old, expect, resume_flag=True)
    assert not is_done(step) and is_stale(step)
    assert "--resume" not in step.argv(fresh=True)
    from gentp_cli.errors import UserError
    with pytest.raises(UserError, match="step 't' failed"):
        run_chain([step], tmp_path)
    assert not old.exists() and (tmp_path / "old.stale-1" / "model.safetensors").is_file()   # kept, not deleted


def test_data_of_an_older_spec_and_models_on_regenerated_data_are_stale(tmp_path):
    from gentp_cli.train.checkpoint import data_content_sha256
    data = tmp_path / "explore"
    _data(data, "small")
    man = json.loads((data / "manifest.json").read_text())
    man["config"]["spec_sha256"] = "old"
    man["shards"][0]["sha256"] = "a" * 64
    (data / "manifest.json").write_text(json.dumps(man))
    want = {"kind": "explore", "preset": "small", "task": "cooking"}
    assert is_done(Step("d", "data", (), data, {**want, "spec_sha256": "old"}))
    edited = Step("d", "data", (), data, {**want, "spec_sha256": "new"})      # the task spec was edited
    assert not is_done(edited) and is_stale(edited)
    out = tmp_path / "m"
    _model(out, {"seed": 0})
    c = json.loads((out / "config.json").read_text())
    c["data"] = {"root": str(data), "content_sha256": data_content_sha256(data)}
    (out / "config.json").write_text(json.dumps(c))
    files = {n: sha256_file(out / n) for n in ("model.safetensors", "config.json")}
    (out / "manifest.json").write_text(json.dumps({"files": files}))
    step = Step("t", "model", (), out, {"method": "ours", "seed": 0})
    assert is_done(step) and not is_stale(step)
    man["shards"][0]["sha256"] = "b" * 64                                     # the data was regenerated
    (data / "manifest.json").write_text(json.dumps(man))
    assert not is_done(step) and is_stale(step)


def test_a_model_that_recorded_its_data_relative_to_another_directory_is_not_stale(tmp_path, monkeypatch):
    """``gentp train --data runs/...`` records the path as given; checked from another working
    directory the chain finds the dataset above the model's folder, not "other data"."""
    from gentp_cli.train.checkpoint import data_content_sha256
    root = tmp_path / "runs" / "reproduce-small"
    data, out = root / "data" / "explore", root / "train" / "m"
    _data(data, "small")
    _model(out, {"seed": 0})
    c = json.loads((out / "config.json").read_text())
    c["data"] = {"root": "runs/reproduce-small/data/explore", "content_sha256": data_content_sha256(data)}
    (out / "config.json").write_text(json.dumps(c))
    (out / "manifest.json").write_text(json.dumps({"files": {n: sha256_file(out / n)
                                                             for n in ("model.safetensors", "config.json")}}))
    step = Step("t", "model", (), out, {"method": "ours", "seed": 0})
    for cwd in (tmp_path, tmp_path / "runs"):                   # where it was trained, and elsewhere
        monkeypatch.chdir(cwd)
        assert is_done(step) and not is_stale(step)
    man = json.loads((data / "manifest.json").read_text())
    man["shards"][0]["sha256"] = "b" * 64                       # the data was regenerated
    (data / "manifest.json").write_text(json.dumps(man))
    assert not is_done(step) and is_stale(step)


def _on_rep(out: Path, rep: Path, digest: str | None) -> None:
    """Make the model in ``out`` say it was trained on the representation in ``rep`` (with its weights'
    checksum ``digest``, or none: a checkpoint written before the checksum was recorded)."""
    c = json.loads((out / "config.json").read_text())
    c["representation"] = {"path": str(rep), "method": "hybrid", **({"model_sha256": digest} if digest else {})}
    (out / "config.json").write_text(json.dumps(c))
    files = {n: sha256_file(out / n) for n in ("model.safetensors", "config.json")}
    (out / "manifest.json").write_text(json.dumps({"files": files}))


def test_models_on_a_representation_retrained_since_are_stale(tmp_path):
    """A transition model is redone when the frozen representation under it is retrained (e.g. on
    regenerated pretraining frames), by its recorded checksum or, written before it, by age."""
    rep = tmp_path / "rep"
    files = _model(rep, {"seed": 0})
    new, old = tmp_path / "new", tmp_path / "old"
    for out, digest in ((new, files["model.safetensors"]), (old, None)):
        _model(out, {"seed": 0})
        _on_rep(out, rep, digest)
    steps = [Step("t", "model", (), out, {"method": "ours", "seed": 0}) for out in (new, old)]
    assert all(is_done(s) and not is_stale(s) for s in steps)
    (rep / "model.safetensors").write_bytes(b"retrained")
    digest = sha256_file(rep / "model.safetensors")
    (rep / "manifest.json").write_text(json.dumps({"files": {"model.safetensors": digest}}))
    t = (old / "model.safetensors").stat().st_mtime
    os.utime(rep / "model.safetensors", (t + 10, t + 10))
    assert all(not is_done(s) and is_stale(s) for s in steps)


def test_search_time_is_redone_for_a_retrained_model(tmp_path):
    files = _model(tmp_path / "m", {"seed": 0})
    out = tmp_path / "st"
    out.mkdir()
    expect = {"rollouts": 10, "time_limit": 60.0, "model": str(tmp_path / "m")}
    step = Step("s", "search_time", (), out, expect)
    (out / "search_time.json").write_text(json.dumps({**expect, "model_sha256": files["model.safetensors"]}))
    assert is_done(step)
    (out / "search_time.json").write_text(json.dumps({**expect, "model_sha256": "0" * 64}))
    assert not is_done(step)


def test_trials_of_a_retrained_model_are_not_current(tmp_path):
    files = _model(tmp_path / "m", {"seed": 0})
    mine = {"id": "a", "model": str(tmp_path / "m"), "model_sha256": files["model.safetensors"]}
    older = {"id": "b", "model": str(tmp_path / "m"), "model_sha256": "0" * 64}
    legacy = {"id": "c", "model": str(tmp_path / "m")}
    elsewhere = {"id": "d", "model": str(tmp_path / "not-here"), "model_sha256": "0" * 64}   # copied results
    assert [t["id"] for t in current_trials([mine, older, legacy, elsewhere])] == ["a", "c", "d"]


def test_trials_of_an_edited_task_spec_are_not_current(tmp_path):
    from gentp_cli.sim.spec import spec_digest
    files = _model(tmp_path / "m", {"seed": 0})
    base = {"task": "cleaning", "model": str(tmp_path / "m"), "model_sha256": files["model.safetensors"]}
    mine = {**base, "id": "a", "spec_sha256": spec_digest("cleaning")}
    edited = {**base, "id": "b", "spec_sha256": "0" * 64}          # the spec's placements changed since
    legacy = {**base, "id": "c"}
    foreign = {**base, "id": "d", "task": "not-a-task-here", "spec_sha256": "0" * 64}
    assert [t["id"] for t in current_trials([mine, edited, legacy, foreign])] == ["a", "c", "d"]


def test_trials_of_an_edited_simulator_are_not_current(tmp_path):
    """A trial executed by other skill code (sim_sha256) is stale; one from before the checksum is kept."""
    from gentp_cli.sim.code_digest import sim_digest
    files = _model(tmp_path / "m", {"seed": 0})
    base = {"task": "cleaning", "model": str(tmp_path / "m"), "model_sha256": files["model.safetensors"]}
    mine = {**base, "id": "a", "sim_sha256": sim_digest()}
    edited = {**base, "id": "b", "sim_sha256": "0" * 64}           # e.g. the skills' routes changed since
    legacy = {**base, "id": "c"}
    assert [t["id"] for t in current_trials([mine, edited, legacy])] == ["a", "c"]
    assert len(sim_digest()) == 64 and sim_digest() == sim_digest()


def test_trials_searched_with_other_settings_do_not_finish_the_eval_step(tmp_path):
    from dataclasses import asdict
    from gentp_cli.plan.sampler_config import SamplerConfig
    out = tmp_path / "eval"
    out.mkdir()
    settings = {"sampler": asdict(SamplerConfig()), "merge": True, "beam": 0, "time_limit": 60.0, "replan": False}
    step = Step("e", "eval", (), out, {"ids": ["a"], "settings": settings})
    (out / "summary.json").write_text("{}")
    for trial, done in [({**settings}, True), ({**settings, "beam": 8}, False),
                        ({**settings, "sampler": {**settings["sampler"], "pixel_choice": "confidence"}}, False),
                        ({**settings, "partial": True}, False), ({**settings, "partial": False}, True),
                        ({**settings, "narrow": False}, False), ({**settings, "narrow": True}, True),
                        ({}, False)]:                                  # {}: a trial from before settings were recorded
        (out / "trials.jsonl").write_text(json.dumps({"id": "a", "model": str(tmp_path / "m"), **trial}) + "\n")
        assert is_done(step) == done, trial


def test_run_chain_skips_finished_and_stops_at_failure(tmp_path):
    done = tmp_path / "done"
    _data(done, "small")
    finished = Step("finished", "data", ("no-such-command",), done, {"preset": "small"})
    failing = Step("failing", "data", ("no-such-command",), tmp_path / "x", {"preset": "small"})
    log = run_chain([finished], tmp_path)
    assert log == [{"step": "finished", "status": "done", "out": str(done)}]
    from gentp_cli.errors import UserError
    with pytest.raises(UserError, match="step 'failing' failed"):
        run_chain([finished, failing], tmp_path)
    saved = json.loads((tmp_path / "chain.json").read_text())
    assert [s["status"] for s in saved["steps"]] == ["done", "failed"]


def test_reproduce_dry_run_lists_steps(tmp_path):
    proc = run_gentp(["experiment", "reproduce", "--preset", "small", "--root", str(tmp_path / "r"), "--tasks",
                      "cooking", "--methods", "ours,daf", "--no-search-time", "--dry-run"])
    assert proc.returncode == 0, proc.stderr
    assert "would run: gentp train transition --preset small" in proc.stdout
    assert "--method daf" in proc.stdout and "--method ours-no-pre" not in proc.stdout
    assert not (tmp_path / "r").exists()                       # a dry run writes nothing


def test_reproduce_bad_input_is_one_line(tmp_path):
    proc = run_gentp(["experiment", "reproduce", "--root", str(tmp_path), "--tasks", "baking", "--dry-run"])
    assert_user_error(proc, "baking", "rearrangement, cleaning, cooking")
    proc = run_gentp(["experiment", "reproduce", "--root", str(tmp_path), "--seeds", "a,b", "--dry-run"])
    assert_user_error(proc, "--seeds")


# ------------------------------------------------------------------------------ quickstart
def test_quickstart_end_to_end_and_its_outputs_count_as_done(quickstart):
    """The whole debug pipeline on Cooking: the plan section, Table III, the recording; every step
    it ran is recognized as done from its manifests, so a second run skips it (run_chain's skipping
    itself: test_run_chain_skips_finished_and_stops_at_failure)."""
    root, proc = quickstart
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = proc.stdout
    assert "== plan for Cooked(food) & OnTop(food, bowl)" in out
    assert "### Table III" in out and "### Table I:" not in out
    assert f"rerun recording: {root / 'plan' / 'plan.rrd'}" in out
    assert (root / "plan" / "plan.rrd").stat().st_size > 0
    plan = json.loads((root / "plan" / "plan.json").read_text())
    assert plan["goal"] == "Cooked(food) & OnTop(food, bowl)"
    ck = model_dir(ExperimentConfig("debug", root), "cooking", "ours", 0)
    assert (ck / "manifest.json").is_file()
    steps = json.loads((root / "chain.json").read_text())["steps"]
    assert {s["status"] for s in steps} <= {"ran", "done"} and any(s["status"] == "ran" for s in steps), steps
    pending = [s.name for s in plan_chain(quickstart_config(root)) if s.kind != "report" and not is_done(s)]
    assert not pending, f"a second quickstart would redo {pending}"
    # every trial records what it ran with: the goal, the spec's, the simulator's and the model's checksums
    from gentp_cli.sim.code_digest import sim_digest
    from gentp_cli.sim.spec import spec_digest
    (ev,) = [s for s in plan_chain(quickstart_config(root)) if s.kind == "eval"]
    goal = json.loads((ev.out / "config.json").read_text())["goal"]
    trials = [json.loads(ln) for ln in (ev.out / "trials.jsonl").read_text().splitlines()]
    assert trials and all(t["goal"] == goal and t["spec_sha256"] == spec_digest("cooking")
                          and t["sim_sha256"] == sim_digest() and t["revision"] and t["model_sha256"]
                          and t["per_layout"] == 0 for t in trials), trials[0]
    # ... and its instances and layout, which the report's breakdown draws again for older trials
    from gentp_cli.report.breakdown import InstanceDeriver
    from gentp_cli.sim.spec import load_spec as _spec
    derive, roles = InstanceDeriver(), set(_spec("cooking").roles)
    for t in trials:
        assert set(t["instances"]) == roles and t["layout"] in {"l1", "l2", "l3"}, t
        assert derive({k: v for k, v in t.items() if k != "instances"}) == t["instances"], t["id"]
    assert "### Table III.food: Cooking, success by food instance" in (root / "report" / "breakdown.md").read_text()
    claims = (root / "report" / "claims.md").read_text()       # the report's claims, from these trials
    assert "### 2. Spatial grounding beats DAF on Cleaning and Cooking: not measured (pooled; comparisons: " \
        "2 not measured)" in claims
    # one model folder named relatively or absolutely is one model: `gentp eval` resumes its trials
    ids = [[j["id"] for j in trial_jobs(EvalConfig("cooking", (m,), trials=2), "Cooked(food)")]
           for m in (Path(os.path.relpath(ck)), ck.resolve())]
    assert ids[0] == ids[1] and str(ck.resolve()) in ids[0][0]
