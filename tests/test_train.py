"""Training end to end on tiny simulator data: checkpoints, resume equivalence, frozen
representation, every method, and one-line errors for bad input."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
import torch
from click.testing import CliRunner
from safetensors.torch import load_file

from gentp_cli.paths import REPO_ROOT
from gentp_cli.provenance import sha256_file
from gentp_cli.train.config import METHODS, MODEL_PRESETS, PRETRAIN_PRESETS, TRANSITION_PRESETS
from gentp_cli.train.pretrain import PretrainRun, run_pretrain
from gentp_cli.train.transition import TransitionRun, run_transition

torch.set_num_threads(2)
MC = MODEL_PRESETS["debug"].with_overrides(input_size=16, width=8, embed_dim=16, hidden=16)
PC = PRETRAIN_PRESETS["debug"].with_overrides(batch_size=4, threads=2, record=False)
TC = TRANSITION_PRESETS["debug"].with_overrides(map_size=16, effect_dim=8, layers=1, threads=2, record=False,
                                                epochs=1)


def _gen(args, out):
    cmd = [sys.executable, "-m", "gentp_cli.cli_data", "gen-data", *args, "--preset", "debug", "--out", str(out),
           "--no-preview"]
    proc = subprocess.run(cmd, cwd=REPO_ROOT, capture_output=True, text=True, timeout=600)
    if proc.returncode != 0:
        pytest.skip(f"data generation failed: {proc.stderr.strip().splitlines()[-1:]}")
    return out


@pytest.fixture(scope="session")
def data(tmp_path_factory, built_assets):
    """Tiny datasets: pretrain (8 train + 4 val Seen), unseen (4 frames), explore (cooking, 2 x 3 steps)."""
    root = tmp_path_factory.mktemp("train-data")
    return {"seen": _gen(["pretrain", "--train-frames", "8", "--val-frames", "4"], root / "seen"),
            "unseen": _gen(["pretrain", "--train-frames", "0", "--val-frames", "4", "--objects", "unseen1"],
                           root / "unseen"),
            "explore": _gen(["explore", "--task", "cooking", "--layouts", "1", "--trajectories", "2", "--steps", "3"],
                            root / "explore")}


@pytest.fixture(scope="session")
def reps(data, tmp_path_factory):
    """Hybrid and symbol-only representations, 1 epoch each."""
    root = tmp_path_factory.mktemp("reps")
    run_pretrain(MC, PC.with_overrides(epochs=1), PretrainRun(data["seen"], root / "hybrid", data["unseen"]))
    run_pretrain(MC.with_overrides(seg=False), PC.with_overrides(epochs=1), PretrainRun(data["seen"], root / "noseg"))
    return {"hybrid": root / "hybrid", "no-seg": root / "noseg"}


def test_pretrain_checkpoint_files_and_metrics(reps):
    out = reps["hybrid"]
    for f in ("model.safetensors", "config.json", "metrics.json", "manifest.json", "best/model.safetensors",
              "last/model.safetensors", "last/state.pt"):
        assert (out / f).is_file(), f
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["kind"] == "representation" and cfg["method"] == "hybrid"
    assert cfg["vocabulary"]["unary"] == ["Cooked", "Soaked", "InHand"] and len(cfg["data"]["manifest_sha256"]) == 64
    best = json.loads((out / "metrics.json").read_text())["best"]
    for k in ("seen/acc", "seen/f1", "seen/mask_iou", "unseen/acc", "unseen/mask_iou", "seen/acc/OnTop"):
        assert k in best, k


def test_resume_reaches_the_same_parameters(data, tmp_path):
    straight, resumed = tmp_path / "a", tmp_path / "b"
    run_pretrain(MC, PC.with_overrides(epochs=2), PretrainRun(data["seen"], straight))
    run_pretrain(MC, PC.with_overrides(epochs=1), PretrainRun(data["seen"], resumed))
    run_pretrain(MC, PC.with_overrides(epochs=2), PretrainRun(data["seen"], resumed, resume=True))
    a = load_file(straight / "last" / "model.safetensors")
    b = load_file(resumed / "last" / "model.safetensors")
    assert a.keys() == b.keys()
    for k in a:
        assert torch.allclose(a[k], b[k], atol=1e-6), k
    hist = json.loads((resumed / "metrics.json").read_text())["history"]
    assert [h["epoch"] for h in hist] == [1, 2]


def test_gradient_clipping_scales_the_total_norm_down_and_reports_it_before():
    from gentp_cli.train.loop import clip_gradients
    lin = torch.nn.Linear(3, 2)
    with torch.no_grad():
        lin.weight.fill_(0.0)
        lin.bias.fill_(0.0)
    (lin(torch.ones(1, 3)) - torch.tensor([[3.0, 4.0]])).pow(2).sum().backward()   # d/dw = -2 (3, 4) per input
    true = torch.cat([p.grad.flatten() for p in lin.parameters()]).norm().item()
    assert true == pytest.approx(20.0)                                              # 10 * sqrt(4 inputs: 3 + bias)
    assert clip_gradients(lin, 0.0) == pytest.approx(true)                          # 0: off
    assert torch.cat([p.grad.flatten() for p in lin.parameters()]).norm().item() == pytest.approx(true)
    assert clip_gradients(lin, 100.0) == pytest.approx(true)                        # under the limit: unchanged
    assert torch.cat([p.grad.flatten() for p in lin.parameters()]).norm().item() == pytest.approx(true)
    assert clip_gradients(lin, 2.0) == pytest.approx(true)
    clipped = torch.cat([p.grad.flatten() for p in lin.parameters()])
    assert clipped.norm().item() == pytest.approx(2.0, rel=1e-4)
    assert torch.allclose(clipped[:3], torch.tensor([-0.6, -0.6, -0.6]), atol=1e-4)   # direction kept


def test_a_clipped_run_records_its_limit_and_every_epoch_its_gradient_norms(data, tmp_path):
    run_pretrain(MC, PC.with_overrides(epochs=1, grad_clip=0.5), PretrainRun(data["seen"], tmp_path / "r"))
    assert json.loads((tmp_path / "r" / "config.json").read_text())["train"]["grad_clip"] == 0.5
    row = json.loads((tmp_path / "r" / "metrics.json").read_text())["history"][0]
    assert 0.0 < row["train/grad_norm"] <= row["train/grad_norm_max"]


def test_best_epoch_counts_the_changed_atoms():
    """Two epochs equal on the plain accuracies: the one right on more changed atoms is the better;
    a validation set where nothing changes scores on the plain accuracies alone."""
    from gentp_cli.train.transition import selection_score
    first = {"pred_acc_1step": 0.981, "pred_acc_multistep": 0.956, "changed_acc_1step": 0.876}
    later = {**first, "changed_acc_1step": 0.961}
    assert selection_score(later) > selection_score(first)
    assert selection_score({**first, "changed_acc_1step": float("nan")}) == pytest.approx(0.981 + 0.956)


@pytest.mark.parametrize("method", METHODS)
def test_transition_methods_train_and_frozen_stays_frozen(method, data, reps, tmp_path):
    rep = reps["no-seg"] if method == "ours-no-seg" else (reps["hybrid"] if method in ("ours", "daf") else None)
    best = run_transition(MC, TC, TransitionRun(method, data["explore"], tmp_path / method, rep))
    assert 0.0 <= best["pred_acc_1step"] <= 1.0 and 0.0 <= best["pred_acc_multistep"] <= 1.0
    cfg = json.loads((tmp_path / method / "config.json").read_text())
    assert cfg["method"] == method and cfg["frozen_representation"] == (rep is not None)
    if rep is not None:          # the representation's weights, so that retraining it makes this stale
        assert cfg["representation"]["model_sha256"] == sha256_file(rep / "model.safetensors")
        before = load_file(rep / "model.safetensors")
        after = load_file(tmp_path / method / "model.safetensors")
        for k, v in before.items():
            assert torch.equal(after[f"rep.{k}"], v), f"frozen parameter {k} changed"


@pytest.mark.parametrize("method", ["ours-no-pre", "daf-no-pre"])
def test_a_from_scratch_method_reproduces_its_checkpoint_for_a_seed(method, data, tmp_path):
    """The w.o. pre encoders are initialised from --seed: a rerun gives the very same weights, another
    seed others. Until the fifty-second session they were drawn before the seed was set, from the
    random RNG a process starts with, so two identical `gentp train transition` runs differed."""
    tc = TC.with_overrides(epochs=1)

    def weights(seed: int, name: str) -> dict[str, torch.Tensor]:
        torch.rand(int(torch.randint(1, 9, (1,))))          # whatever the caller's RNG did before
        run_transition(MC, tc.with_overrides(seed=seed), TransitionRun(method, data["explore"], tmp_path / name))
        return load_file(tmp_path / name / "model.safetensors")

    a, again, other = weights(0, "a"), weights(0, "again"), weights(1, "other")
    assert a.keys() == again.keys() and all(torch.equal(a[k], again[k]) for k in a)
    assert not torch.equal(a["rep.encoder.body.0.weight"], other["rep.encoder.body.0.weight"])


def test_a_fresh_representation_leaves_the_callers_rng_as_it_was():
    from gentp_cli.train.transition import build_representation
    torch.manual_seed(5)
    build_representation("daf-no-pre", None, MC, seed=3)
    after = torch.rand(4)
    torch.manual_seed(5)
    assert torch.equal(after, torch.rand(4))


def test_cached_embeddings_give_the_same_losses_as_encoding(data, reps):
    """A frozen f_enc is run once per state (encode_states); the losses must equal re-encoding."""
    import numpy as np
    from gentp_cli.train.frames import encode_states, load_trajectories, open_checked
    from gentp_cli.train.transition import build_model, build_representation, rollout_loss
    rep, _ = build_representation("ours", reps["hybrid"], MC)
    model = build_model("ours", rep, TC).eval()
    trajs = load_trajectories(open_checked(data["explore"], "explore"), rep.cfg.input_size, rep.cfg.max_objects)
    cache = encode_states(model.encode, trajs.states, "cpu", batch=3)
    assert cache.shape == (len(trajs.states), rep.cfg.max_objects, rep.dim)
    win = trajs.windows(2)[:3]
    frames, acts = trajs.window_batch(win, 2, "cpu")
    xs = list(cache[torch.from_numpy(trajs.window_states(win, 2))].unbind(1))
    with torch.no_grad():
        a = rollout_loss(model, frames, acts, TC, True)
        b = rollout_loss(model, frames, acts, TC, True, xs)
    for k in a:
        assert torch.allclose(a[k], b[k], atol=1e-5), k
    assert np.all(trajs.window_states(win, 2)[:, 1] == trajs.window_states(win, 2)[:, 0] + 1)


@pytest.mark.parametrize("method", ["ours-no-pre", "daf-no-pre"])
def test_from_scratch_decoders_learn_from_observed_frames_only_not_from_the_alignment(method, data):
    """Sec. III-C aligns predicted states through *frozen* f_syb and f_seg. Trained from scratch
    (w.o. pre), the decoders must still take no gradient from the rollout's alignment losses, only
    from the observed frames' own labels, while the rollout trains the transition and the encoder;
    when they did, Ours w.o. pre read InHand with F1 0.00 on its own training frames."""
    from gentp_cli.train.frames import load_trajectories, open_checked
    from gentp_cli.train.transition import build_model, build_representation, rollout_loss
    rep, _ = build_representation(method, None, MC)
    model = build_model(method, rep, TC)
    trajs = load_trajectories(open_checked(data["explore"], "explore"), rep.cfg.input_size, rep.cfg.max_objects)
    frames, acts = trajs.window_batch(trajs.windows(2)[:3], 2, "cpu")
    out = rollout_loss(model, frames, acts, TC, False)
    decoders = [p for m in (rep.symbols, rep.seg) if m is not None for p in m.parameters()]
    transition = [p for n, p in model.named_parameters() if not n.startswith("rep.")]

    def grads(loss):
        model.zero_grad()
        loss.backward(retain_graph=True)
        return [p.grad.abs().sum().item() if p.grad is not None else 0.0 for p in decoders], \
            [p.grad is not None and p.grad.abs().sum().item() > 0 for p in rep.encoder.parameters()], \
            [p.grad is not None and p.grad.abs().sum().item() > 0 for p in transition]

    dec, enc, trans = grads(out["loss"] - out["rep"])             # the rollout's terms alone
    assert max(dec) == 0.0, "the alignment losses trained f_syb / f_seg"
    assert any(enc) and any(trans)
    dec, _, _ = grads(out["rep"])                                  # the observed frames' labels
    assert max(dec) > 0.0
    assert all(p.requires_grad for p in decoders)                  # unfrozen again after the rollout


def _cli(args):
    from gentp_cli.cli import main
    from gentp_cli.cli_train import register
    register(main)
    return CliRunner().invoke(main, args)


def _one_line_error(res, *frags):
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("gentp: error:") and "Traceback" not in res.output, res.output
    for f in frags:
        assert f in lines[0], lines[0]


def test_bad_input_is_one_line_exit_2(data, reps, tmp_path):
    _one_line_error(_cli(["train", "pretrain", "--data", str(data["explore"]), "--out", str(tmp_path / "x")]),
                    "explore dataset", "needs a pretrain")
    _one_line_error(_cli(["train", "pretrain", "--data", str(tmp_path / "nope"), "--out", str(tmp_path / "x")]),
                    "does not exist")
    _one_line_error(_cli(["train", "transition", "--data", str(data["explore"]), "--out", str(tmp_path / "y"),
                          "--method", "ours-no-seg", "--rep", str(reps["hybrid"])]), "hybrid", "ours-no-seg")
    _one_line_error(_cli(["train", "transition", "--data", str(data["explore"]), "--out", str(tmp_path / "y"),
                          "--method", "ours"]), "needs --rep")
    _one_line_error(_cli(["train", "transition", "--data", str(data["explore"]), "--out", str(tmp_path / "y"),
                          "--rep", str(tmp_path)]), "no checkpoint")
    bad = tmp_path / "badvoc"
    bad.mkdir()
    cfg = json.loads((reps["hybrid"] / "config.json").read_text())
    cfg["vocabulary"]["unary"] = ["Dirty"]
    (bad / "config.json").write_text(json.dumps(cfg))
    (bad / "model.safetensors").write_bytes((reps["hybrid"] / "model.safetensors").read_bytes())
    _one_line_error(_cli(["train", "transition", "--data", str(data["explore"]), "--out", str(tmp_path / "y"),
                          "--rep", str(bad)]), "Dirty")
    tilted = tmp_path / "tilted"                   # pretrained on frames that show the held object
    tilted.mkdir()
    cfg = json.loads((reps["hybrid"] / "config.json").read_text())
    assert cfg["data"]["held_tilt"] == 0.0, cfg["data"]
    cfg["data"]["held_tilt"] = 1.2
    (tilted / "config.json").write_text(json.dumps(cfg))
    (tilted / "model.safetensors").write_bytes((reps["hybrid"] / "model.safetensors").read_bytes())
    _one_line_error(_cli(["train", "transition", "--data", str(data["explore"]), "--out", str(tmp_path / "y"),
                          "--rep", str(tilted)]), "--held-tilt 1.2", "--held-tilt 0.0")
    _one_line_error(_cli(["train", "pretrain", "--data", str(data["seen"]), "--out", str(reps["hybrid"])]),
                    "--resume")
    _one_line_error(_cli(["train", "transition", "--data", str(data["explore"]), "--out", str(tmp_path / "y"),
                          "--method", "ours-no-pre", "--grad-clip", "-1"]), "--grad-clip", "0: off")


def test_a_checkpoint_records_the_hand_tilt_of_its_data_and_older_ones_read_as_pointing_down(tmp_path):
    """data_ref carries gen-data --held-tilt into the checkpoint; the planner executes with it."""
    from gentp_cli.train.checkpoint import data_ref, held_tilt_of
    for tilt, config in ((1.2, {"task": "cooking", "held_tilt": 1.2}), (0.0, {"task": "cooking"})):
        root = tmp_path / f"d{tilt}"
        root.mkdir()
        (root / "manifest.json").write_text(json.dumps({"kind": "explore", "config": config, "shards": []}))
        ref = data_ref(root)
        assert ref["held_tilt"] == tilt
        assert held_tilt_of({"data": ref}) == tilt
    assert held_tilt_of({"data": {"root": "x", "content_sha256": "y"}}) == 0.0      # trained before the option


def test_a_bar_written_to_a_log_redraws_rarely_and_on_a_terminal_each_second(monkeypatch):
    """A chain's log gets a bar line every LOG_INTERVAL_S, not one per batch with its loss."""
    import io
    import time

    from gentp_cli import progress

    log = io.StringIO()
    bar = progress.bar(range(400), desc="epoch", file=log)
    for i in bar:                                    # 2 s: a plain tqdm redraws ~20 times
        time.sleep(0.005)
        bar.set_postfix(loss=f"{1.0 / (i + 1):.4f}", refresh=False)
    bar.close()
    assert log.getvalue().count("\r") <= 3          # start, end, maybe one more
    assert "400/400" in log.getvalue()

    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    assert progress.bar(range(3), file=Tty()).mininterval == 1.0
    assert progress.bar(range(3), file=io.StringIO()).mininterval == progress.LOG_INTERVAL_S
