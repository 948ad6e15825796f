"""Scaling past one process: the Ray backend of gen-data and eval gives the local backend's
results (same shard checksums, same trial records), and 2-process gloo DDP training gives a
checkpoint that loads like a single-process one with the same metrics (within tolerance)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from conftest import assert_user_error, run_gentp
from gentp_cli.experiment.chain import plan_chain
from gentp_cli.experiment.quickstart import quickstart_config

ray = pytest.importorskip("ray", reason="the Ray extra is not installed (pip install 'gentp[ray]')")

PRETRAIN = ["gen-data", "pretrain", "--preset", "debug", "--train-frames", "8", "--val-frames", "4",
            "--shard-size", "4", "--no-preview"]


def _shards(root: Path) -> list[tuple[str, str]]:
    return [(s["file"], s["sha256"]) for s in json.loads((root / "manifest.json").read_text())["shards"]]


def _ok(proc) -> str:
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc.stdout


@pytest.fixture(scope="module")
def local_data(built_assets, tmp_path_factory):
    root = tmp_path_factory.mktemp("scale")
    _ok(run_gentp([*PRETRAIN, "--out", str(root / "pre")]))
    return root


def test_ray_gen_data_same_shards_as_local(local_data, tmp_path):
    out = tmp_path / "ray"
    text = _ok(run_gentp([*PRETRAIN, "--out", str(out), "--backend", "ray", "--workers", "2"], timeout=900))
    assert "Ray" in text
    assert _shards(out) == _shards(local_data / "pre")
    man = json.loads((out / "manifest.json").read_text())
    assert {(s["backend"], s["workers"]) for s in man["shards"]} == {("ray", 2)}


def _with(args: list[str], **flags: str) -> list[str]:
    """``args`` with the value of each ``--flag`` replaced."""
    args = list(args)
    for name, value in flags.items():
        args[args.index(f"--{name}") + 1] = value
    return args


def test_ray_eval_same_trials_as_local(quickstart, tmp_path):
    """The quickstart's own eval step (local backend, one worker) run again on Ray with 2 workers."""
    root, proc = quickstart
    assert proc.returncode == 0, proc.stderr[-3000:]
    (step,) = [s for s in plan_chain(quickstart_config(root)) if s.kind == "eval"]
    runs = {}
    for backend, out in (("local", step.out), ("ray", tmp_path / "eval-ray")):
        if backend == "ray":
            _ok(run_gentp(_with([str(a) for a in step.args], backend="ray", workers="2", out=str(out)), timeout=900))
        trials = [json.loads(ln) for ln in (out / "trials.jsonl").read_text().splitlines()]
        runs[backend] = {t["id"]: (t["found"], t["plan"], t["success"], t["nodes_expanded"]) for t in trials}
        assert json.loads((out / "config.json").read_text())["backend"] == backend
    assert runs["ray"] == runs["local"] and len(runs["local"]) == 2


def test_ray_address_needs_ray_backend(tmp_path):
    assert_user_error(run_gentp([*PRETRAIN, "--out", str(tmp_path / "x"), "--ray-address", "auto"]),
                      "--ray-address needs --backend ray")


# ------------------------------------------------------------------------------------- DDP
def test_ddp_gloo_two_processes_matches_single(local_data, tmp_path):
    from gentp_cli.models.representation import Representation
    from gentp_cli.train.checkpoint import MODEL, load_model, read_config
    from gentp_cli.train.config import ModelConfig
    metrics = {}
    for n in (1, 2):
        out = tmp_path / f"rep-{n}"
        _ok(run_gentp(["train", "pretrain", "--preset", "debug", "--data", str(local_data / "pre"), "--epochs", "2",
                       "--record", "false", "--devices", str(n), "--out", str(out)], timeout=600))
        m = json.loads((out / "metrics.json").read_text())
        assert m["devices"] == n
        metrics[n] = m["best"]
        rep = Representation(ModelConfig.from_dict(read_config(out, "representation")["model"]))
        load_model(out / MODEL, rep)                      # the DDP checkpoint loads like any other
    for key in ("seen/acc", "seen/mask_iou", "train/loss"):
        assert metrics[2][key] == pytest.approx(metrics[1][key], abs=0.02), key
