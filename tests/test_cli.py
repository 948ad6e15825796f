"""The ``gentp`` command line end to end, through the installed console script (subprocess).

Bad input of every kind must end in exactly one stderr line starting ``gentp: error:``, exit
status 2 and no traceback. Every run writes under a tmp folder ($GENTP_RUNS, --out); imports go
into a tmp copy of the library, so ``assets/`` is never modified.
"""

from __future__ import annotations

import hashlib
import json
import re

import pytest
import trimesh

from conftest import assert_user_error, run_gentp
from gentp_cli.paths import REPO_ROOT


@pytest.fixture()
def runs(tmp_path):
    """Environment for a CLI run: default outputs under tmp."""
    return {"GENTP_RUNS": str(tmp_path / "runs")}


def _sha(path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


# --------------------------------------------------------------------------------------- help
@pytest.mark.parametrize("args, words", [
    ([], ["assets", "bench", "--version", "--help"]),
    (["bench"], ["oracle"]),
    (["bench", "oracle"], ["--task", "--layout", "--objects", "--episodes", "--seed", "--record", "--out",
                           "oracle success: K/N"]),
    (["assets"], ["build", "import"]),
    (["assets", "build"], ["--out", "--force"]),
    (["assets", "import"], ["MESH", "--category", "--name", "--split", "--out", "food", "unseen3"]),
])
def test_help_mentions_every_option(args, words):
    proc = run_gentp([*args, "--help"])
    assert proc.returncode == 0, proc.stderr
    text = " ".join(proc.stdout.split())       # undo click's line wrapping
    for word in words:
        assert word in text, f"'gentp {' '.join(args)} --help' does not mention {word!r}:\n{proc.stdout}"
    assert proc.stderr == ""


# ---------------------------------------------------------------------------- oracle, end to end
@pytest.mark.sim
def test_bench_oracle_records_a_successful_episode(built_assets, tmp_path, runs):
    out = tmp_path / "oracle-out"
    proc = run_gentp(["bench", "oracle", "--task", "cooking", "--layout", "1", "--episodes", "1", "--record",
                      "--out", str(out)], env=runs)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "Traceback" not in proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert re.fullmatch(r"oracle success: 1/1", lines[-1]), proc.stdout
    assert any(line.startswith("seed 0 [l1] SUCCESS") for line in lines), proc.stdout
    result = json.loads((out / "results.json").read_text())
    for key in ("task", "layout", "objects", "episodes", "seed", "successes", "success_rate", "wall_s",
                "revision", "measured_at", "episodes_detail"):
        assert key in result, key
    assert (result["task"], result["layout"], result["objects"], result["episodes"], result["seed"]) == \
        ("cooking", "l1", "seen", 1, 0)
    assert result["successes"] == 1 and result["success_rate"] == 1.0 and result["wall_s"] > 0
    (ep,) = result["episodes_detail"]
    assert ep["seed"] == 0 and ep["layout"] == "l1" and ep["success"] is True
    assert set(ep["instances"]) == {"food", "bowl", "pan"}
    assert [(s["skill"], s["target"]) for s in ep["steps"]] == \
        [("pick", "food"), ("place", "pan"), ("pick", "pan"), ("pour", "bowl")]
    for s in ep["steps"]:
        assert {"pixel", "point", "success", "reason", "steps", "effects"} <= set(s)
    rrd = out / "oracle.rrd"
    assert rrd.is_file() and rrd.stat().st_size > 10_000, "recording missing or nearly empty"
    assert rrd.read_bytes()[:4] == b"RRF2", "not a rerun recording"
    assert not (tmp_path / "runs").exists() or not any((tmp_path / "runs").iterdir()), "--out was not honoured"


# ------------------------------------------------------------------- bad input: fails fast
_FAST_PROBE = """
import sys
from gentp_cli.cli import run
for args in {cases!r}:
    sys.argv = ["gentp", *args]
    try:
        run()
    except SystemExit as e:
        assert e.code == 2, (args, e.code)
heavy = sorted(m for m in ("torch", "mani_skill", "sapien") if m in sys.modules)
print("loaded:", ",".join(heavy))
"""


def test_bad_task_or_goal_fails_before_torch_and_the_simulator_load(tmp_path):
    """A typo in a task, goal or object set is reported in well under a second: no command
    imports torch, ManiSkill or SAPIEN (5-9 s on 2 cores) before its input is checked."""
    import subprocess
    import sys
    cases = [["plan", "--task", "baking", "--goal", "Cooked(food)", "--model", str(tmp_path)],
             ["plan", "--task", "cooking", "--goal", "Cooked(bowl2)", "--model", str(tmp_path)],
             ["eval", "--task", "baking", "--model", str(tmp_path)],
             ["gen-data", "explore", "--task", "baking", "--out", str(tmp_path / "x")],
             ["bench", "oracle", "--task", "cooking", "--objects", "unseen9", "--out", str(tmp_path / "o")],
             ["experiment", "reproduce", "--root", str(tmp_path / "r"), "--tasks", "baking", "--dry-run"]]
    proc = subprocess.run([sys.executable, "-c", _FAST_PROBE.format(cases=cases)], capture_output=True, text=True,
                          cwd=str(REPO_ROOT), timeout=120)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stderr.count("gentp: error:") == len(cases), proc.stderr
    assert proc.stdout.strip() == "loaded:", proc.stdout


# ------------------------------------------------------------------------- bad input: oracle
@pytest.mark.parametrize("extra, fragments", [
    (["--task", "nope"], ["nope", "cleaning", "cooking", "rearrangement"]),
    (["--task", "cooking", "--layout", "9"], ["'9'", "l1", "l2", "l3"]),
    (["--task", "cooking", "--layout", "l7"], ["l7", "l1", "l3"]),
    (["--task", "cooking", "--objects", "unseen9"], ["unseen9", "seen", "unseen1"]),
    (["--task", "cooking", "--objects", "food_kiwi_00,bowl_00,pan_0"], ["food_kiwi_00", "food_apple_00"]),
    (["--task", "cooking", "--objects", "bowl_00,pan_0"], ["role 'food'"]),
    (["--task", "cooking", "--episodes", "0"], ["--episodes", "0"]),
    (["--task", "cooking", "--episodes", "-3"], ["--episodes"]),
    (["--task", "cooking", "--seed", "-1"], ["seed"]),
    (["--task", "cooking", "--episodes", "two"], ["--episodes", "two"]),
    (["--layout", "1"], ["--task"]),
], ids=["unknown-task", "unknown-layout-number", "unknown-layout-name", "unknown-object-set",
        "unknown-instance", "no-instance-for-a-role", "zero-episodes", "negative-episodes", "negative-seed",
        "non-integer-episodes", "missing-task"])
def test_bad_oracle_input_is_one_error_line(built_assets, runs, extra, fragments):
    episodes = [] if "--episodes" in extra else ["--episodes", "1"]
    proc = run_gentp(["bench", "oracle", *extra, *episodes, "--out", runs["GENTP_RUNS"]], env=runs)
    assert_user_error(proc, *fragments)


def test_oracle_out_under_a_file_is_one_error_line(built_assets, tmp_path, runs):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder\n")
    proc = run_gentp(["bench", "oracle", "--task", "cooking", "--episodes", "1", "--out", str(blocker / "run")],
                     env=runs)
    assert_user_error(proc, str(blocker))


def _tasks_with(tmp_path, name: str, text: str):
    folder = tmp_path / "tasks"
    folder.mkdir(exist_ok=True)
    (folder / f"{name}.toml").write_text(text)
    return folder


def test_malformed_spec_file_is_one_error_line(tmp_path, runs):
    folder = _tasks_with(tmp_path, "broken", 'name = "broken\n[roles.food]\ncategory = \n')
    proc = run_gentp(["bench", "oracle", "--task", "broken", "--episodes", "1"],
                     env={**runs, "GENTP_TASKS": str(folder)})
    assert_user_error(proc, "broken.toml", "malformed")


def test_spec_with_an_unknown_goal_predicate_is_one_error_line(tmp_path, runs):
    text = (REPO_ROOT / "tasks" / "cooking.toml").read_text()
    text = re.sub(r'(?m)^goal = .*$', 'goal = "Hot(food) & OnTop(food, bowl)"', text)
    text = re.sub(r'(?m)^name = .*$', 'name = "hot"', text)
    text = re.sub(r'(?m)^env_id = .*$', 'env_id = "GenTP-Hot-v0"', text)
    folder = _tasks_with(tmp_path, "hot", text)
    proc = run_gentp(["bench", "oracle", "--task", "hot", "--episodes", "1"],
                     env={**runs, "GENTP_TASKS": str(folder)})
    assert_user_error(proc, "hot.toml", "Hot", "OnTop")


def test_spec_missing_a_key_is_one_error_line(tmp_path, runs):
    text = (REPO_ROOT / "tasks" / "cooking.toml").read_text()
    text = re.sub(r'(?m)^goal = .*$', "", text).replace('name = "cooking"', 'name = "nogoal"')
    text = re.sub(r'(?m)^env_id = .*$', 'env_id = "GenTP-Nogoal-v0"', text)
    folder = _tasks_with(tmp_path, "nogoal", text)
    proc = run_gentp(["bench", "oracle", "--task", "nogoal", "--episodes", "1"],
                     env={**runs, "GENTP_TASKS": str(folder)})
    assert_user_error(proc, "nogoal.toml", "goal")


# ------------------------------------------------------------------------- assets import
@pytest.fixture()
def library(assets_copy):
    """(tmp library copy, sha256 of its manifest before the command)."""
    return assets_copy, _sha(assets_copy / "manifest.json")


@pytest.fixture()
def meshes(tmp_path):
    good = tmp_path / "brick.obj"
    trimesh.creation.box(extents=[0.06, 0.04, 0.035]).export(good)
    not_mesh = tmp_path / "notes.obj"
    not_mesh.write_text("this is not a mesh\n")
    garbage_stl = tmp_path / "noise.stl"
    garbage_stl.write_bytes(b"\x00\x01garbage" * 5)
    return {"good": good, "not_mesh": not_mesh, "garbage_stl": garbage_stl, "missing": tmp_path / "missing.obj"}


@pytest.mark.parametrize("mesh, options, fragments", [
    ("missing", ["--category", "food", "--name", "x1"], ["missing.obj", "does not exist"]),
    ("not_mesh", ["--category", "food", "--name", "x1"], ["notes.obj"]),
    ("garbage_stl", ["--category", "food", "--name", "x1"], ["noise.stl"]),
    ("good", ["--category", "furniture", "--name", "x1"], ["furniture", "food, household, bowl, towel, pan"]),
    ("good", ["--category", "food", "--name", "x1", "--split", "shared"], ["shared", "seen, unseen1"]),
    ("good", ["--category", "food", "--name", "bad name!"], ["bad name!"]),
    ("good", ["--category", "bowl", "--name", "bowl_00"], ["bowl_00"]),
], ids=["missing-path", "not-a-mesh", "garbage-stl", "unknown-category", "bad-split", "bad-name",
        "procedural-name"])
def test_bad_import_input_is_one_error_line(library, meshes, runs, mesh, options, fragments):
    root, before = library
    proc = run_gentp(["assets", "import", str(meshes[mesh]), *options, "--out", str(root)],
                     env={**runs, "GENTP_ASSETS": str(root)})
    assert_user_error(proc, *fragments)
    assert _sha(root / "manifest.json") == before, "a failed import changed the manifest"
    assert not (root / "objects" / "x1").exists()


def test_import_into_an_unbuilt_library_is_one_error_line(meshes, tmp_path, runs):
    proc = run_gentp(["assets", "import", str(meshes["good"]), "--category", "food", "--name", "x1", "--out",
                      str(tmp_path / "nowhere")], env=runs)
    assert_user_error(proc, "gentp assets build")


def test_import_adds_the_mesh_to_the_library(library, meshes, runs):
    root, before = library
    real_manifest = REPO_ROOT / "assets" / "manifest.json"
    real_before = _sha(real_manifest) if real_manifest.exists() else None
    proc = run_gentp(["assets", "import", str(meshes["good"]), "--category", "food", "--name", "cli_brick",
                      "--split", "unseen2", "--out", str(root)], env={**runs, "GENTP_ASSETS": str(root)})
    assert proc.returncode == 0, proc.stderr
    assert "imported cli_brick" in proc.stdout
    manifest = json.loads((root / "manifest.json").read_text())
    assert manifest["instances"]["cli_brick"]["category"] == "food"
    assert "cli_brick" in manifest["sets"]["unseen2"]
    assert _sha(root / "manifest.json") != before
    if real_before is not None:
        assert _sha(real_manifest) == real_before, "the real assets/ was modified"
