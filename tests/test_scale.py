"""Scaling past one process: the Ray backend of gen-data and eval gives the local backend's
results (same shard checksums, same trial records), and 2-process gloo DDP training gives a
checkpoint that loads like a single-process one with the same metrics (within tolerance)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from conftest import assert_user_error, run_gentp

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
    _ok(run_gentp(["gen-data", "explore", "--preset", "debug", "--task", "cooking", "--layouts", "1",
                   "--trajectories", "2", "--steps", "3", "--no-preview", "--out", str(root / "exp")]))
    return root


def test_ray_gen_data_same_shards_as_local(local_data, tmp_path):
    out = tmp_path / "ray"
    text = _ok(run_gentp([*PRETRAIN, "--out", str(out), "--backend", "ray", "--workers", "2"], timeout=900))
    assert "Ray" in text
    assert _shards(out) == _shards(local_data / "pre")
    man = json.loads((out / "manifest.json").read_text())
    assert {(s["backend"], s["workers"]) for s in man["shards"]} == {("ray", 2)}


def test_ray_eval_same_trials_as_local(local_data, tmp_path):
    rep, ck = tmp_path / "rep", tmp_path / "ours"
    _ok(run_gentp(["train", "pretrain", "--preset", "debug", "--data", str(local_data / "pre"), "--epochs", "1",
                   "--record", "false", "--out", str(rep)]))
    _ok(run_gentp(["train", "transition", "--preset", "debug", "--data", str(local_data / "exp"), "--rep", str(rep),
                   "--epochs", "1", "--record", "false", "--out", str(ck)]))
    runs = {}
    for backend in ("local", "ray"):
        out = tmp_path / f"eval-{backend}"
        _ok(run_gentp(["eval", "--task", "cooking", "--model", str(ck), "--trials", "2", "--workers", "2",
                       "--backend", backend, "--out", str(out)], timeout=900))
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
