"""The data stage: ``gentp gen-data pretrain|explore`` and ``gentp data inspect|merge``.

Tiny datasets (a few frames and trajectories) are made once per session in this process (one
simulator, warm renderer) and reused; the 2-worker runs, the killed run and the bad-input runs
go through worker processes or the command line. Checked: byte-identical shards with 1 and 2
workers and after a kill + ``--resume``; stored labels equal the predicates recomputed from
the stored poses; ``data inspect`` prints the balance table; merge of ``--shard i/n`` parts;
bad input ends in one line and exit status 2.

The CLI runs as ``python -m gentp_cli.cli_data`` (``gentp`` with gen-data and data registered)
until cli.py registers the commands itself.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import assert_user_error
from gentp_cli.config import (EXPLORE_PRESETS, PRETRAIN_PRESETS, ExploreDataConfig, PretrainDataConfig,
                              field_docs)
from gentp_cli.errors import UserError
from gentp_cli.paths import REPO_ROOT

TINY_PRETRAIN = ["--train-frames", "8", "--val-frames", "4", "--shard-size", "4", "--frames-per-scene", "2",
                 "--p-in-hand", "0.3"]
TINY_EXPLORE = ["--task", "rearrangement", "--trajectories", "2", "--steps", "3", "--shard-size", "1"]


def cli(args: list[str], timeout: float = 240, **kw) -> subprocess.CompletedProcess:
    """``gentp <args>`` in a subprocess (stdout/stderr as text)."""
    return subprocess.run([sys.executable, "-m", "gentp_cli.cli_data", *args], capture_output=True, text=True,
                          cwd=str(REPO_ROOT), timeout=timeout, **kw)


def _config(cls, presets, args: list[str]):
    """The config the CLI builds from debug + ``--flag value`` pairs."""
    fields = {a[2:].replace("-", "_"): v for a, v in zip(args[::2], args[1::2])}
    return presets["debug"].with_overrides(**fields)


def _generate(kind: str, out: Path, args: list[str], workers: int = 1, resume: bool = False):
    from gentp_cli.data.generate import run_gen_explore, run_gen_pretrain
    from gentp_cli.data.shards import RunOptions
    opts = RunOptions(out=out, workers=workers, resume=resume, preview=False, progress=False)
    if kind == "pretrain":
        return run_gen_pretrain(_config(PretrainDataConfig, PRETRAIN_PRESETS, args), "debug", opts)[0]
    return run_gen_explore(_config(ExploreDataConfig, EXPLORE_PRESETS, args), "debug", opts)[0]


def _shas(root: Path) -> dict[str, str]:
    return {r["file"]: r["sha256"] for r in json.loads((root / "manifest.json").read_text())["shards"]}


@pytest.fixture(scope="session")
def pretrain_ref(built_assets, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("data") / "pretrain"
    _generate("pretrain", out, TINY_PRETRAIN)
    return out


@pytest.fixture(scope="session")
def explore_ref(built_assets, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("data") / "explore"
    _generate("explore", out, TINY_EXPLORE)
    return out


# ------------------------------------------------------------------------------- pure, fast
def test_every_config_field_has_help_and_round_trips():
    for cls, presets in ((PretrainDataConfig, PRETRAIN_PRESETS), (ExploreDataConfig, EXPLORE_PRESETS)):
        docs = field_docs(cls)
        assert set(docs) == set(cls.__dataclass_fields__), f"{cls.__name__} fields without a docstring"
        for cfg in presets.values():
            assert cls.from_dict(json.loads(json.dumps(cfg.to_dict()))) == cfg
    assert PRETRAIN_PRESETS["paper"].train_frames == 10_000 and PRETRAIN_PRESETS["paper"].val_frames == 1_000
    assert EXPLORE_PRESETS["paper"].trajectories == 500 and EXPLORE_PRESETS["paper"].steps == 20
    with pytest.raises(UserError, match="unknown PretrainDataConfig field"):
        PretrainDataConfig.from_dict({"frames": 3})


def _looking_down(depth: np.ndarray, masks: dict):
    """A Frame of a camera 1 m above the origin looking straight down (world z = 1 - depth)."""
    from gentp_cli.sim.camera import Frame
    h, w = depth.shape
    K = np.array([[10.0, 0, w / 2], [0, 10.0, h / 2], [0, 0, 1]])
    extrinsic = np.array([[1.0, 0, 0, 0], [0, -1, 0, 0], [0, 0, -1, 1]])
    return Frame(np.zeros((h, w, 3), np.uint8), depth.astype(np.float32), np.zeros((h, w), np.int32), K, extrinsic,
                 masks)


def test_release_skills_aim_at_the_floor_of_a_container_with_floor_share():
    from gentp_cli.data.explore import _choose, floor_pixels
    depth = np.full((8, 8), 0.7)                                 # a rim 0.3 m high ...
    depth[3:5, 3:5] = 0.98                                       # ... around a floor 0.02 m high
    flat = np.zeros((8, 8), bool)
    flat[:, :2] = True
    f = _looking_down(depth, {"bowl": np.ones((8, 8), bool), "table": flat})
    assert sorted(map(tuple, floor_pixels(f, f.masks["bowl"]))) == [(3, 3), (3, 4), (4, 3), (4, 4)]
    assert len(floor_pixels(f, flat)) == flat.sum()               # a flat surface is all floor
    low = depth.copy()
    low[3:5, 3:5] = 0.73                                          # 3 cm deep: a plate or a burner, no floor
    assert len(floor_pixels(_looking_down(low, {}), np.ones((8, 8), bool))) == 64
    rng = np.random.default_rng(0)
    draws = [_choose(rng, f, ["bowl"], None, floor_share=1.0) for _ in range(60)]
    released = [p for s, _, p in draws if s in ("place", "pour")]
    picked = [p for s, _, p in draws if s == "pick"]
    assert released and all(3 <= r <= 4 and 3 <= c <= 4 for r, c in released)
    assert any(not (3 <= r <= 4 and 3 <= c <= 4) for r, c in picked)   # pick still draws the whole mask
    a, b = np.random.default_rng(1), np.random.default_rng(1)
    assert [_choose(a, f, ["bowl"], None) for _ in range(20)] == [_choose(b, f, ["bowl"], None, 0.0) for _ in range(20)]


def test_thompson_skill_choice_learns_which_skills_fail_in_a_context():
    from gentp_cli.data.skill_odds import SkillOdds, context
    from gentp_cli.symbols import BINARY, UNARY
    u, b = np.zeros((3, len(UNARY)), np.int8), np.zeros((3, 3, len(BINARY)), np.int8)
    b[0, 1, BINARY.index("OnTop")] = 1
    empty = context(u, b)
    u[0, UNARY.index("InHand")] = 1
    holding = context(u, b)
    assert empty == ("OnTop",) and holding == ("InHand", "OnTop")
    works = {empty: {"pick"}, holding: {"place", "pour"}}          # what can succeed in each context

    def explore(seed: int) -> list[tuple[str, bool]]:
        rng, odds, ctx, out = np.random.default_rng(seed), SkillOdds(("pick", "place", "pour")), empty, []
        for _ in range(200):
            skill = odds.draw(rng, ctx)
            ok = skill in works[ctx] and rng.random() < 0.7
            odds.update(ctx, skill, ok)
            out.append((skill, skill in works[ctx]))
            ctx = (holding if ctx == empty else empty) if ok else ctx
        return out

    steps = explore(0)
    doomed = [not can for _, can in steps[100:]]
    assert sum(doomed) / len(doomed) < 0.1                          # uniform, never twice in a row: 0.3-0.55
    assert any(a[0] == b[0] == "pick" for a, b in zip(steps, steps[1:]))    # a failed pick is retried
    assert any(doomed)                                              # failures are still tried now and then
    assert explore(0) == steps and explore(1) != steps              # seeded


def test_success_weighted_targets_keep_every_working_target_and_seldom_aim_at_a_fixture():
    from gentp_cli.data.target_odds import TargetOdds
    names = ["food", "bowl", "pan", "counter", "stove", "table"]
    works = {"food", "bowl", "pan"}                                  # a pick of a fixture never grasps

    def explore(seed: int) -> list[str]:
        rng, odds, out = np.random.default_rng(seed), TargetOdds(), []
        for _ in range(300):
            t = odds.draw(rng, "pick", names, ("OnTop",))
            odds.update(("OnTop",), "pick", t, t in works and rng.random() < 0.8)
            out.append(t)
        return out

    late = explore(0)[150:]
    share = {t: late.count(t) / len(late) for t in names}
    assert sum(share[t] for t in names if t not in works) < 0.15         # uniform: 0.5
    assert all(share[t] > 0.2 for t in works)                           # probability matching, not argmax
    assert any(t not in works for t in late)                            # a failing target is still tried
    odds = TargetOdds()
    assert np.allclose(odds.weights("pick", names, ()), 1 / 6)          # untried: uniform
    odds.update(("InHand",), "pick", "food", False)
    assert np.allclose(odds.weights("pick", names, ()), 1 / 6)          # counts are per context
    assert explore(0)[150:] == late and explore(1)[150:] != late        # seeded


def test_dense_labels_round_trip():
    from gentp_cli import symbols
    from gentp_cli.data.labels import dense_labels, truth_from_dense
    box = symbols.Box((0, 0, 0), (1, 1, 1))
    state = symbols.SceneState({"a": symbols.Body("a", box, cooked=True), "b": symbols.Body("b", box)}, held="b")
    truth = symbols.evaluate(state, ["a", "b"])
    u, b = dense_labels(truth, ["a", "b"], 4)
    assert (u[2:] == -1).all() and b[0, 0, 0] == -1 and u[0, 0] == 1 and u[1, 2] == 1
    assert truth_from_dense(u, b, ["a", "b"]) == truth


def test_skill_and_fixture_names_match_the_simulator():
    from gentp_cli.data.schema import FIXTURES, SKILLS
    from gentp_cli.sim.skills import SKILLS as SIM_SKILLS
    from gentp_cli.sim.spec import FIXTURE_TYPES
    assert SKILLS == SIM_SKILLS and FIXTURES == FIXTURE_TYPES


# ------------------------------------------------------------------------------ determinism


@pytest.mark.sim
@pytest.mark.parametrize("kind", ["pretrain", "explore"])
def test_two_workers_give_the_same_bytes_as_one(kind, pretrain_ref, explore_ref, tmp_path):
    ref = pretrain_ref if kind == "pretrain" else explore_ref
    man = _generate(kind, tmp_path / "w2", TINY_PRETRAIN if kind == "pretrain" else TINY_EXPLORE, workers=2)
    assert man.complete
    assert _shas(tmp_path / "w2") == _shas(ref)
    assert len(_shas(ref)) == len(man.plan) >= 2


@pytest.mark.sim
def test_start_flags_soak_the_towel_before_the_first_frame_of_the_same_scene(explore_ref, tmp_path):
    from gentp_cli.data.reader import open_dataset
    _generate("explore", tmp_path / "wet", TINY_EXPLORE[:3] + ["1", "--steps", "1", "--start-flags", "1"])
    wet = next(open_dataset(tmp_path / "wet").trajectories())
    dry = next(open_dataset(explore_ref).trajectories())
    assert wet["start_flags"] == ["towel:soaked"] and dry["start_flags"] == []
    soaked = wet["atoms"].index("Soaked(towel)")
    assert wet["predicates"][0, soaked] and not dry["predicates"][0, soaked]
    w, d = wet["states"][0], dry["states"][0]
    np.testing.assert_allclose(w["poses"], d["poses"], atol=1e-6)         # the same scene, only the flag
    towel = d["masks"][d["names"].index("towel")]
    assert towel.sum() > 20 and (w["masks"][w["names"].index("towel")] == towel).all()
    blue = lambda s: s["rgb"][towel].astype(float) @ [-0.5, -0.5, 1.0]   # the soaked colour is blue
    assert blue(w).mean() > blue(d).mean() + 20
    assert json.loads((tmp_path / "wet" / "manifest.json").read_text())["config"]["start_flags"] == 1.0


@pytest.mark.sim
def test_thompson_exploration_is_seeded_recorded_and_changes_the_data(tmp_path):
    args = ["--task", "rearrangement", "--trajectories", "2", "--steps", "4", "--shard-size", "2"]
    for name, extra in (("a", ["--skill-choice", "thompson"]), ("b", ["--skill-choice", "thompson"]), ("u", []),
                        ("t", ["--skill-choice", "thompson", "--target-choice", "success"])):
        _generate("explore", tmp_path / name, args + extra)
    assert _shas(tmp_path / "a") == _shas(tmp_path / "b")               # the odds are seeded with the shard
    assert _shas(tmp_path / "a") != _shas(tmp_path / "u")
    assert _shas(tmp_path / "t") != _shas(tmp_path / "a")
    config = json.loads((tmp_path / "a" / "manifest.json").read_text())["config"]
    assert config["skill_choice"] == "thompson" and config["target_choice"] == "uniform"
    config = json.loads((tmp_path / "t" / "manifest.json").read_text())["config"]
    assert config["target_choice"] == "success"


@pytest.mark.sim
def test_object_set_draws_each_trajectorys_instances_from_the_set_by_its_seed(built_assets, tmp_path):
    """--object-set seen: the food (and bowl) change between trajectories, every one is a Seen
    instance, drawn from the trajectory's own seed as the env draws an eval episode's (so the
    bytes do not depend on the shards), and `--objects explored` then means that set."""
    from types import SimpleNamespace

    from gentp_cli.data.reader import open_dataset
    from gentp_cli.objects.library import load_library
    from gentp_cli.plan.object_sets import explored_instances
    from gentp_cli.sim.instances import choose_instances
    from gentp_cli.sim.spec import load_spec
    out = tmp_path / "many"
    _generate("explore", out, ["--task", "cooking", "--trajectories", "2", "--steps", "1", "--shard-size", "3",
                               "--object-set", "seen"])
    library, roles = load_library(), load_spec("cooking").roles
    seen = {i.name for c in set(roles.values()) for i in library.of_set("seen", c)}
    foods = []
    for t in open_dataset(out).trajectories():
        s = t["states"][0]
        got = {n: i for n, i in zip(s["names"], s["instances"]) if n in roles}
        want = choose_instances(roles, library, "seen", np.random.default_rng(t["seed"]))
        assert got == {r: i.name for r, i in want.items()}
        assert set(got.values()) <= seen
        foods.append(got["food"])
    assert len(foods) == 6 and len(set(foods)) >= 3, foods
    config = json.loads((out / "manifest.json").read_text())["config"]
    assert config["object_set"] == "seen" and config["objects"] == []
    assert explored_instances(SimpleNamespace(data_root=out, path=out, config={})) == "seen"
    assert_user_error(cli(["gen-data", "explore", "--task", "cooking", "--object-set", "nope", "--out",
                           str(tmp_path / "x")]), "unknown --object-set 'nope'; valid: seen")
    assert_user_error(cli(["gen-data", "explore", "--object-set", "seen", "--objects", "food_apple_00",
                           "--out", str(tmp_path / "y")]), "give --objects or --object-set, not both")
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()


@pytest.mark.sim
def test_a_dataset_written_before_skill_choice_existed_is_still_the_same_dataset(explore_ref, tmp_path):
    import shutil
    old = tmp_path / "old"
    shutil.copytree(explore_ref, old)
    man = json.loads((old / "manifest.json").read_text())
    del man["config"]["skill_choice"], man["config"]["target_choice"]
    (old / "manifest.json").write_text(json.dumps(man))
    _generate("explore", old, TINY_EXPLORE, resume=True)                # nothing to do, no "different dataset"
    assert _shas(old) == _shas(explore_ref)
    line = assert_user_error(cli(["gen-data", "explore", *TINY_EXPLORE, "--skill-choice", "thompson", "--out", str(old)]),
                             "already holds a different dataset")
    assert "skill_choice = 'uniform' vs 'thompson'" in line


@pytest.mark.sim
def test_a_pretraining_set_written_before_pick_categories_existed_is_still_the_same_dataset(pretrain_ref, tmp_path):
    import shutil
    old = tmp_path / "old"
    shutil.copytree(pretrain_ref, old)
    man = json.loads((old / "manifest.json").read_text())
    man["config"].pop("pick_categories")
    (old / "manifest.json").write_text(json.dumps(man))
    line = assert_user_error(cli(["gen-data", "pretrain", *TINY_PRETRAIN, "--out", str(old)]),
                             "already holds a different dataset")      # written when bowls were never picked
    assert "pick_categories" in line
    _generate("pretrain", old, TINY_PRETRAIN + ["--pick-categories", "food,household,towel"], resume=True)
    assert _shas(old) == _shas(pretrain_ref)                             # nothing regenerated


@pytest.mark.sim
def test_pretraining_holds_only_the_pick_categories_and_holds_a_container(built_assets, tmp_path):
    from gentp_cli.data.reader import open_dataset
    out = tmp_path / "bowls"
    _generate("pretrain", out, ["--train-frames", "8", "--val-frames", "0", "--shard-size", "4",
                                "--frames-per-scene", "2", "--p-in-hand", "1.0", "--pick-categories", "bowl,pan"])
    held = [s["categories"][s["held"]] for s in open_dataset(out).frames("train") if s["held"] >= 0]
    assert held and set(held) <= {"bowl", "pan"}, held


def test_pretraining_scenes_put_objects_on_the_microwaves_roof_only_with_p_roof(built_assets):
    """The microwave's roof is a surface a place reaches (exploration: 314 states of the small
    Rearrangement data); a scene puts objects there with --p-roof, never on another fixture's top."""
    from gentp_cli.data.scenes import draw_layout, draw_scene
    from gentp_cli.objects.library import load_library
    library = load_library()

    def tops(p_roof: float) -> list[str]:
        cfg = PretrainDataConfig(p_roof=p_roof, objects_per_scene=(6, 6))
        out = []
        for k in range(12):
            scene = draw_scene(library, cfg, np.random.default_rng(k))
            out += [pl.on for pl in draw_layout(scene, cfg, np.random.default_rng(100 + k)).place.values() if pl.top]
        return out
    assert tops(0.0) == []
    assert tops(1.0) and set(tops(1.0)) == {"microwave"}


@pytest.mark.sim
def test_an_object_on_the_microwaves_roof_is_labelled_on_top_and_not_inside(built_assets, tmp_path):
    from gentp_cli.data.reader import open_dataset
    out = tmp_path / "roof"
    _generate("pretrain", out, ["--train-frames", "4", "--val-frames", "0", "--shard-size", "4",
                                "--frames-per-scene", "4", "--objects-per-scene", "6,6", "--p-roof", "1.0",
                                "--p-container", "0", "--p-stack", "0", "--p-in-hand", "0"])
    on_roof = 0
    for s in open_dataset(out).frames("train"):
        mw = s["names"].index("microwave")
        for i, cat in enumerate(s["categories"]):
            if cat != "fixture":
                on, inside = s["binary"][i, mw]
                assert not (inside and s["boxes"][i][0][2] > 0.4), f"{s['names'][i]} on the roof read as inside"
                on_roof += int(on and not inside)
    assert on_roof > 0


def test_a_killed_run_resumes_to_the_uninterrupted_dataset(pretrain_ref, tmp_path):
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "gentp_cli.cli_data", "gen-data", "pretrain", *TINY_PRETRAIN,
                             "--out", str(out), "--no-preview"], cwd=str(REPO_ROOT),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 180
    try:
        while time.time() < deadline and proc.poll() is None:
            man = out / "manifest.json"
            if man.is_file() and json.loads(man.read_text())["shards"]:
                break
            time.sleep(0.02)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    done = _shas(out)
    assert 1 <= len(done) < len(_shas(pretrain_ref)), f"the run was not killed mid-way: {done}"
    assert_user_error(cli(["data", "inspect", str(out)]), "unfinished")
    assert_user_error(cli(["gen-data", "pretrain", *TINY_PRETRAIN, "--out", str(out), "--no-preview"]),
                      "--resume")
    _generate("pretrain", out, TINY_PRETRAIN, resume=True)
    assert _shas(out) == _shas(pretrain_ref)
    assert not list(out.rglob("*.partial"))
    assert sorted(p.relative_to(out).as_posix() for p in out.rglob("*.h5")) == sorted(_shas(out))


# ---------------------------------------------------------------------------------- content
@pytest.mark.sim
def test_stored_labels_equal_predicates_recomputed_from_stored_poses(pretrain_ref, explore_ref):
    from gentp_cli.data.labels import recompute
    from gentp_cli.data.reader import open_dataset
    from gentp_cli.objects.library import load_library
    lib = load_library()
    samples = [s for split in ("train", "val") for s in open_dataset(pretrain_ref).frames(split)]
    samples += [s for t in open_dataset(explore_ref).trajectories() for s in t["states"]]
    positives = 0
    for s in samples:
        u, b = recompute(s, lib)
        assert np.array_equal(u, s["unary"]) and np.array_equal(b, s["binary"]), s["names"]
        positives += int((s["binary"] == 1).sum())
    assert len(samples) == 12 + 2 * 4 and positives > 0


@pytest.mark.sim
def test_every_stored_state_satisfies_the_planners_invariants(pretrain_ref, explore_ref):
    from gentp_cli.data.reader import open_dataset
    from gentp_cli.plan.invariants import Invariants, label_truth
    samples = [s for split in ("train", "val") for s in open_dataset(pretrain_ref).frames(split)]
    samples += [s for t in open_dataset(explore_ref).trajectories() for s in t["states"]]
    for s in samples:
        truth = label_truth(s["unary"], s["binary"])
        roles = sum(c != "fixture" for c in s["categories"])
        assert Invariants.build(len(s["names"]), roles).explain(truth) == [], (s["names"], truth.nonzero())
    assert any(s["held"] >= 0 for s in samples)                 # the held-object invariants were exercised


@pytest.mark.sim
def test_preconditions_count_every_attempted_step_in_its_hand_cell(explore_ref):
    from gentp_cli.data.reader import open_dataset
    from gentp_cli.data.schema import NOT_VISIBLE, SKILLS
    from gentp_cli.plan.preconditions import fit
    trajs = list(open_dataset(explore_ref).trajectories())
    counts = fit(explore_ref).counts
    steps = [(k, s, ok, r) for t in trajs for k, (s, ok, r) in enumerate(zip(t["skills"], t["success"], t["reasons"]))
             if r != NOT_VISIBLE]
    assert counts[..., 1].sum() == len(steps) > 0
    assert counts[..., 0].sum() == sum(bool(ok) for _, _, ok, _ in steps)
    for t in trajs:                                # a refused pick is counted where something is held
        for k, r in enumerate(t["reasons"]):
            if r == "already holding":
                assert t["states"][k]["held"] >= 0
    assert (counts[SKILLS.index("pick"), 1:, :, 0] == 0).all()    # no pick ever succeeds with a full hand
    assert (counts[SKILLS.index("pick"), :, 1, 0] == 0).all()     # nor on a fixture


@pytest.mark.sim
def test_frames_and_steps_hold_what_the_issue_lists(pretrain_ref, explore_ref):
    from gentp_cli.data.reader import open_dataset
    f = next(open_dataset(pretrain_ref).frames("val"))
    n = len(f["names"])
    assert f["rgb"].shape == (128, 128, 3) and f["depth"].dtype == np.float32 and f["seg"].shape == (128, 128)
    assert f["masks"].shape == (n, 128, 128) and f["unary"].shape == (n, 3) and f["binary"].shape == (n, n, 2)
    assert {"counter", "sink", "stove", "microwave", "table"} <= set(f["names"])
    assert all(c == "fixture" or i.startswith(c) for c, i in zip(f["categories"], f["instances"]))
    t = next(open_dataset(explore_ref).trajectories())
    assert len(t["states"]) == 4 and len(t["skills"]) == 3
    assert all(a != b for a, b in zip(t["skills"], t["skills"][1:])), "the same skill twice in a row"
    for k, (target, pixel, reason) in enumerate(zip(t["targets"], t["pixels"], t["reasons"])):
        mask = t["states"][k]["masks"][t["states"][k]["names"].index(target)]
        assert reason == "target not visible" or mask[pixel[0], pixel[1]], (k, target, pixel)
    assert t["predicates"].shape == (4, len(t["atoms"]))


@pytest.mark.sim
def test_inspect_prints_counts_balance_and_samples(pretrain_ref, explore_ref, tmp_path):
    proc = cli(["data", "inspect", str(pretrain_ref), "--samples", "2", "--png", str(tmp_path / "png")])
    assert proc.returncode == 0, proc.stderr[-2000:]
    for word in ("train: 8 frames", "val: 4 frames", "positives", "negatives", "Cooked", "Soaked", "InHand",
                 "OnTop", "Inside"):
        assert word in proc.stdout, proc.stdout
    assert len(list((tmp_path / "png").glob("*.png"))) == 2
    proc = cli(["data", "inspect", str(explore_ref), "--samples", "0"])
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "failure reasons" in proc.stdout and "trajectories per layout: kitchen 2" in proc.stdout


@pytest.mark.sim
def test_goal_coverage_counts_the_states_whose_labels_satisfy_each_literal(explore_ref, pretrain_ref):
    from gentp_cli.data.goal_coverage import goal_coverage
    from gentp_cli.plan.effects import trajectory_atoms
    from gentp_cli.plan.symbolic import atom_keys
    from gentp_cli.sim.spec import load_spec
    from gentp_cli.symbols import parse_goal
    names = list(load_spec("rearrangement").names)
    goal = "OnTop(A, counter) & !InHand(A) & Soaked(towel)"
    n_states, n_trajs, rows = goal_coverage(explore_ref, parse_goal(goal, names), names)
    col = {k: j for j, k in enumerate(atom_keys(names))}
    truth = [atoms for _, _, atoms in trajectory_atoms(explore_ref, names)]     # literal by literal, by hand
    lits = ([t[:, col["OnTop(A,counter)"]] for t in truth], [~t[:, col["InHand(A)"]] for t in truth],
            [t[:, col["Soaked(towel)"]] for t in truth])
    whole = [a & b & c for a, b, c in zip(*lits)]
    assert (n_states, n_trajs) == (sum(len(t) for t in truth), len(truth)) == (8, 2)
    for row, per_traj in zip(rows, [*lits, whole]):
        assert (row.states, row.trajectories) == (sum(int(v.sum()) for v in per_traj),
                                                  sum(bool(v.any()) for v in per_traj)), row
    assert rows[0].states > 0 and rows[-1].label == "the whole goal"
    proc = cli(["data", "inspect", str(explore_ref), "--samples", "0", "--goal", goal])
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "goal coverage (ground truth; 8 states in 2 trajectories)" in proc.stdout
    assert f"OnTop(A, counter)  {rows[0].states:>8d}" in proc.stdout
    assert_user_error(cli(["data", "inspect", str(explore_ref), "--goal", "Cooked(food)"]), "unknown object 'food'")
    assert_user_error(cli(["data", "inspect", str(pretrain_ref), "--goal", "InHand(A)"]),
                      "--goal needs an exploration dataset")


@pytest.mark.sim
def test_plan_coverage_counts_each_prefix_of_consecutive_steps(explore_ref):
    from gentp_cli.data.plan_coverage import parse_plan, plan_coverage
    from gentp_cli.data.reader import open_dataset
    from gentp_cli.sim.spec import load_spec
    from gentp_cli.symbols import parse_goal
    names = list(load_spec("rearrangement").names)
    trajs = list(open_dataset(explore_ref).trajectories())
    steps = list(zip(trajs[0]["skills"], trajs[0]["targets"]))[:2]        # the first two steps of trajectory 0
    text = ", ".join(f"{s} {t}" for s, t in steps)
    assert parse_plan(text, names) == steps
    oracle = [(st.skill, st.target) for st in load_spec("rearrangement").oracle]
    assert parse_plan(" oracle ", names, oracle) == oracle and len(oracle) >= 2

    def by_hand(k: int, need_success: bool, then_not_held: bool = False) -> int:   # from the reader's names
        n = 0
        for tr in trajs:
            rows = list(zip(tr["skills"], tr["targets"], tr["success"]))
            held = tr["predicates"][:, tr["atoms"].index("InHand(A)")]
            n += sum(all(rows[t + j][:2] == steps[j] and (rows[t + j][2] or not need_success) for j in range(k))
                     and (not then_not_held or not held[t + k]) for t in range(len(rows) - k + 1))
        return n
    cov = plan_coverage(explore_ref, steps, names, parse_goal("!InHand(A)", names))
    assert cov.trajectories == len(trajs) == 2
    assert cov.attempted == (by_hand(1, False), by_hand(2, False)) and cov.attempted[1] >= 1
    assert cov.succeeded == (by_hand(1, True), by_hand(2, True))
    assert cov.succeeded[1] <= cov.attempted[1] <= cov.attempted[0]
    assert cov.goal_reached == by_hand(2, True, then_not_held=True) <= cov.succeeded[1]
    proc = cli(["data", "inspect", str(explore_ref), "--samples", "0", "--plan", text])
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "plan coverage (consecutive steps in 2 trajectories)" in proc.stdout
    assert f"{text}  {cov.attempted[1]:>9d}  {cov.succeeded[1]:>9d}" in proc.stdout
    assert_user_error(cli(["data", "inspect", str(explore_ref), "--plan", "pick food"]),
                      "--plan step 'pick food' is not '<skill> <name>'")
    assert_user_error(cli(["data", "inspect", str(explore_ref), "--plan", "stir A"]), "skill in pick, place, pour")


@pytest.mark.sim
def test_shard_parts_merge_into_the_whole_dataset(explore_ref, tmp_path):
    parts = []
    for i in range(2):
        parts.append(tmp_path / f"part{i}")
        from gentp_cli.data.generate import run_gen_explore
        from gentp_cli.data.shards import RunOptions
        run_gen_explore(_config(ExploreDataConfig, EXPLORE_PRESETS, TINY_EXPLORE), "debug",
                        RunOptions(out=parts[-1], shard_of=(i, 2), preview=False, progress=False))
    assert_user_error(cli(["data", "merge", str(parts[0]), "--out", str(tmp_path / "half")]), "miss 1 of 2")
    proc = cli(["data", "merge", *map(str, parts), "--out", str(tmp_path / "whole")])
    assert proc.returncode == 0, proc.stderr
    assert _shas(tmp_path / "whole") == _shas(explore_ref)


# -------------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("args, fragment", [
    (["gen-data", "explore", "--task", "nosuch"], "unknown task 'nosuch'"),
    (["gen-data", "explore", "--task", "cooking", "--trajectories", "0"], "--trajectories must be at least 1"),
    (["gen-data", "explore", "--task", "cooking", "--skill-choice", "greedy"],
     "unknown --skill-choice 'greedy'; valid: uniform, thompson"),
    (["gen-data", "pretrain", "--train-frames", "-3"], "--train-frames must be 0 or more"),
    (["gen-data", "pretrain", "--train-frames", "0", "--val-frames", "0"], "nothing to generate"),
    (["gen-data", "pretrain", "--pick-categories", "food,spoon"],
     "--pick-categories must name distinct categories of food, household, bowl, towel, pan (got food,spoon)"),
    (["gen-data", "pretrain", "--workers", "0"], "--workers must be at least 1"),
    (["gen-data", "explore", "--task", "cooking", "--held-tilt", "2"], "--held-tilt must lie in [-1.5, 1.5] radians"),
    (["gen-data", "explore", "--task", "cooking", "--start-flags", "1.5"], "--start-flags must lie in [0, 1]"),
    (["gen-data", "pretrain", "--shard", "2/2"], "--shard '2/2'"),
    (["data", "inspect", "/nonexistent/dataset"], "does not exist"),
])
def test_bad_input_is_one_line_and_exit_2(args, fragment, tmp_path):
    assert_user_error(cli(args + (["--out", str(tmp_path / "o")] if args[0] == "gen-data" else [])), fragment)


@pytest.mark.sim
def test_a_folder_with_another_dataset_is_refused(pretrain_ref):
    line = assert_user_error(cli(["gen-data", "pretrain", *TINY_PRETRAIN, "--seed", "1", "--out", str(pretrain_ref)]),
                             "already holds a different dataset")
    assert "seed" in line


@pytest.mark.sim
@pytest.mark.parametrize("damage, fragment", [("truncate", "truncated"), ("flip", "corrupt"), ("delete", "missing")])
def test_a_damaged_shard_is_named_on_read(damage, fragment, pretrain_ref, tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(pretrain_ref, copy)
    shard = copy / "train" / "shard_00001.h5"
    data = shard.read_bytes()
    if damage == "truncate":
        shard.write_bytes(data[: len(data) // 2])
    elif damage == "flip":
        shard.write_bytes(data[:-100] + bytes([data[-100] ^ 0xFF]) + data[-99:])
    else:
        shard.unlink()
    assert_user_error(cli(["data", "inspect", str(copy)]), "train/shard_00001.h5", fragment)


@pytest.mark.sim
def test_effects_count_the_atoms_each_attempted_step_changed(explore_ref):
    from gentp_cli.data.reader import open_dataset
    from gentp_cli.data.schema import NOT_VISIBLE, SKILLS
    from gentp_cli.plan.effects import fit
    from gentp_cli.plan.symbolic import atom_keys
    trajs = list(open_dataset(explore_ref).trajectories())
    names = list(trajs[0]["states"][0]["names"])
    eff = fit(explore_ref, names)
    keys = atom_keys(names)
    steps = [(t, k) for t in trajs for k, r in enumerate(t["reasons"]) if r != NOT_VISIBLE]
    assert eff.attempts.sum() == len(steps) > 0
    held = keys.index(f"InHand({names[0]})")       # every successful pick of name 0 changed InHand(name 0)
    picks = sum(1 for t, k in steps if t["skills"][k] == "pick" and t["targets"][k] == names[0] and t["success"][k])
    assert eff.changed[SKILLS.index("pick"), 0, held] == picks
    assert (eff.changed <= eff.attempts[..., None]).all()


def test_specs_start_objects_only_where_pretraining_scenes_put_them(tmp_path):
    """A task that starts an object where no pretraining scene has one is named (the Cleaning
    distractors stood at x = -0.44 and were read as in the sink / on the stove)."""
    from gentp_cli.data.coverage import coverage_warnings
    from gentp_cli.sim.spec import list_specs, load_spec
    assert {name: coverage_warnings(load_spec(name)) for name in list_specs()} == {n: [] for n in list_specs()}
    src = list_specs()["cleaning"].read_text()
    moved = src.replace('at = [0.10, -0.36]', 'at = [-0.44, -0.27]')
    assert moved != src
    path = tmp_path / "cleaning-old.toml"
    path.write_text(moved)
    lines = coverage_warnings(load_spec(path))
    assert len(lines) == 1 and "A starts on the counter at x -0.46..-0.42" in lines[0]
