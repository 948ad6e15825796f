"""Shapes of every model module (as documented in their docstrings) and a tiny overfit test."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from gentp_cli.models import DAFModel, GroundedTransition, Representation, TransitionModel
from gentp_cli.models.encoder import ResNet18, SmallCNN
from gentp_cli.models.heads import MaskDecoder, SymbolHeads
from gentp_cli.models.observation import map_to_pixel, mask_colour, object_inputs, pixel_to_map
from gentp_cli.symbols import BINARY, UNARY
from gentp_cli.train.config import MODEL_PRESETS, TRANSITION_PRESETS
from gentp_cli.train.frames import frames_from_arrays
from gentp_cli.train.losses import change_loss, seg_loss, symbol_loss
from gentp_cli.train.metrics import IoUMeter, PredicateCounter

torch.set_num_threads(2)
B, K = 2, 5
U, BN = len(UNARY), len(BINARY)


def _batch(size=128, K=K, B=B):
    g = torch.Generator().manual_seed(0)
    valid = torch.ones(B, K, dtype=torch.bool)
    valid[:, -1] = False
    return {"rgb": torch.rand(B, 3, size, size, generator=g), "masks": torch.rand(B, K, size, size, generator=g),
            "depth": torch.rand(B, 1, size, size, generator=g), "valid": valid}


def test_backbones_and_heads_shapes():
    x = torch.rand(3, 6, 32, 32)
    assert SmallCNN(6, 8, 16)(x).shape == (3, 16)
    assert ResNet18(6, 8, 16)(x).shape == (3, 16)
    u, b = SymbolHeads(16, 8, U, BN)(torch.rand(B, K, 16))
    assert u.shape == (B, K, U) and b.shape == (B, K, K, BN)
    assert MaskDecoder(16, 8, 32)(torch.rand(B, K, 16)).shape == (B, K, 32, 32)


def test_binary_heads_equal_the_mlp_on_concatenated_pairs():
    """The factorized first layer computes exactly head([x_i, x_j]) for every ordered pair."""
    torch.manual_seed(0)
    heads, x = SymbolHeads(16, 8, U, BN), torch.randn(B, K, 16)
    _, got = heads(x)
    pairs = torch.cat([x.unsqueeze(2).expand(B, K, K, 16), x.unsqueeze(1).expand(B, K, K, 16)], dim=-1)
    want = torch.cat([h(pairs) for h in heads.binary], dim=-1)
    assert torch.allclose(got, want, atol=1e-5)
    assert not torch.allclose(got, got.transpose(1, 2), atol=1e-3)     # ordered: P(i, j) != P(j, i)


def test_channels_last_decoders_compute_the_plain_layers_and_their_gradients():
    """f_seg and f_aff run channels-last for speed: same outputs and gradients as the layers applied to
    an ordinary (contiguous) tensor."""
    torch.manual_seed(0)
    seg, x = MaskDecoder(16, 8, 32), torch.randn(B, K, 16, requires_grad=True)
    got = seg(x)
    plain = seg.up(torch.relu(seg.fc(x.reshape(B * K, 16)).reshape(B * K, seg.c0, 4, 4))).reshape(B, K, 32, 32)
    assert torch.allclose(got, plain, atol=1e-5)
    g1, = torch.autograd.grad(got.square().sum(), x)
    g2, = torch.autograd.grad(plain.square().sum(), x)
    assert torch.allclose(g1, g2, atol=1e-4)
    aff = GroundedTransition(Representation(MODEL_PRESETS["debug"]), TRANSITION_PRESETS["debug"]).aff
    skill, xt = torch.tensor([0, 2]), torch.randn(2, aff.skill.embedding_dim)
    h = aff.fc(torch.cat([xt, aff.skill(skill)], dim=-1)).reshape(2, aff.c0, 4, 4)
    assert torch.allclose(aff.hidden(skill, xt), aff.up[:-1](torch.relu(h)), atol=1e-5)


def test_mask_loss_on_valid_slots_only_is_the_all_slot_loss_and_gradient():
    """Training decodes f_seg for the valid slots only: the mask loss and its gradient are those of
    decoding every slot (padded slots weigh 0), and a padded slot's logits are 0."""
    torch.manual_seed(0)
    rep = Representation(MODEL_PRESETS["debug"])
    b, x = _batch(32), torch.randn(B, K, rep.dim, requires_grad=True)
    fast = rep.decode_mask(x, b["valid"])
    assert fast.shape == (B, K, 32, 32) and not fast[~b["valid"]].any()
    assert torch.allclose(fast[b["valid"]], rep.decode_mask(x)[b["valid"]], atol=1e-5)
    g_fast, = torch.autograd.grad(seg_loss(fast, b["masks"], b["valid"]), x)
    g_all, = torch.autograd.grad(seg_loss(rep.decode_mask(x), b["masks"], b["valid"]), x)
    assert torch.allclose(g_fast, g_all, atol=1e-6) and g_fast[b["valid"]].abs().sum() > 0
    none = torch.zeros(B, K, dtype=torch.bool)
    assert not rep.decode_mask(x, none).any()


def test_object_inputs_and_pixel_maps():
    b = _batch()
    assert object_inputs(b, 32, False).shape == (B, K, 6, 32, 32)
    assert object_inputs(b, 32, True).shape == (B, K, 8, 32, 32)
    px = torch.tensor([[0, 0], [127, 127], [64, 32]])
    idx = pixel_to_map(px, 32)
    assert idx.tolist() == [0, 32 * 32 - 1, 16 * 32 + 8]
    assert (pixel_to_map(map_to_pixel(idx, 32), 32) == idx).all()


def test_mask_colour_is_the_mean_colour_inside_the_mask_and_its_size():
    rgb = torch.zeros(1, 3, 64, 64)
    rgb[0, 2, :16, :16] = 0.8                                   # a blue square in the corner
    masks = torch.zeros(1, 2, 64, 64)
    masks[0, 0, :16, :16] = 1                                   # slot 0: the square; slot 1: empty
    stats = mask_colour({"rgb": rgb, "masks": masks}, 32)
    assert torch.allclose(stats[0, 0], torch.tensor([0.0, 0.0, 0.8, 0.25]))
    assert (stats[0, 1] == 0).all()
    cfg = MODEL_PRESETS["debug"].with_overrides(input_size=16, mask_stats=True)
    b = _batch()
    x = Representation(cfg).encode(b)
    assert x.shape == (B, K, cfg.embed_dim) and (x[:, -1] == 0).all(), "padded slots still embed to zero"


def test_full_res_colour_keeps_a_tiny_objects_colour_that_the_downsampled_mask_mixes():
    """A 3x3 red object on grey (like the Cooking apple at a few dozen pixels): its full-resolution
    statistics are its own colour, the model-side ones (64x64 soft mask) are not."""
    rgb = np.full((1, 128, 128, 3), 128, np.uint8)
    rgb[0, 61:64, 61:64] = (204, 20, 25)
    masks = np.zeros((1, 1, 128, 128), bool)
    masks[0, 0, 61:64, 61:64] = True
    fs = frames_from_arrays(rgb, np.ones((1, 128, 128), np.float32), masks, np.zeros((1, 1, U), np.int8),
                            np.zeros((1, 1, 1, BN), np.int8), 64, 3)
    b = fs.batch(np.array([0]))
    full = b["colour"][0, 0]
    assert torch.allclose(full[:3], torch.tensor([204, 20, 25]) / 255.0, atol=1e-4)
    assert torch.isclose(full[3], torch.tensor(9 / 128 ** 2).sqrt())
    assert (b["colour"][0, 1:] == 0).all(), "padded slots have no colour"
    low = mask_colour(b, 64)[0, 0]
    assert (low[:3] - full[:3]).abs().max() > 0.1, "at 64x64 the object's colour mixes with the grey"
    cfg = MODEL_PRESETS["debug"].with_overrides(input_size=64, mask_stats=True, full_res_colour=True, max_objects=3)
    rep = Representation(cfg)
    b2 = {**b, "colour": b["colour"].clone()}
    b2["colour"][0, 0, 0] = 0.0                                 # only the full-resolution red changes
    assert not torch.allclose(rep.encode(b)[0, 0], rep.encode(b2)[0, 0]), "the model reads batch['colour']"
    same = Representation(cfg.with_overrides(full_res_colour=False))
    assert torch.allclose(same.encode(b)[0, 0], same.encode(b2)[0, 0]), "off: it does not"


@pytest.mark.parametrize("use_depth", [False, True])
def test_representation_shapes(use_depth):
    cfg = MODEL_PRESETS["debug"].with_overrides(use_depth=use_depth, input_size=16)
    rep = Representation(cfg)
    out = rep(_batch())
    D = cfg.embed_dim
    assert out["x"].shape == (B, K, D) and out["unary"].shape == (B, K, U)
    assert out["binary"].shape == (B, K, K, BN) and out["mask"].shape == (B, K, 16, 16)
    assert (out["x"][:, -1] == 0).all(), "padded slots embed to zero"
    no_seg = Representation(cfg.with_overrides(seg=False))
    assert no_seg.seg is None and "mask" not in no_seg(_batch())


def test_transition_and_daf_shapes():
    cfg = MODEL_PRESETS["debug"].with_overrides(input_size=16, max_objects=K)
    tcfg = TRANSITION_PRESETS["debug"].with_overrides(map_size=16, effect_dim=8)
    rep = Representation(cfg)
    x = rep.encode(_batch())
    skill, target, pixel = torch.tensor([0, 2]), torch.tensor([1, 3]), torch.tensor([[5, 9], [127, 0]])
    g = GroundedTransition(rep, tcfg)
    assert g.effect_map(skill, x[:, 0]).shape == (B, 16, 16, 8)
    x1 = g.transition(x, skill, target, pixel)
    assert x1.shape == (B, K, cfg.embed_dim) and (x1[:, -1] == 0).all()
    mask = torch.zeros(16, 16, dtype=torch.bool)
    mask[2:4, 5:8] = True
    xs, px = g.transition_all_pixels(x[:1], 1, 2, mask=mask)
    assert xs.shape == (6, K, cfg.embed_dim) and px.shape == (6, 2)
    # the batched variant equals one transition per pixel
    one = g.transition(x[:1].expand(6, -1, -1), torch.ones(6, dtype=torch.long), torch.full((6,), 2), px)
    assert torch.allclose(one, xs, atol=1e-5)
    d = DAFModel(rep, tcfg)
    assert d.transition(x, skill, target, torch.rand(B, 3)).shape == (B, K, cfg.embed_dim)
    assert d.feasibility(x, skill, target, torch.rand(B, 3)).shape == (B,)
    assert isinstance(g, TransitionModel) and isinstance(d, TransitionModel)
    assert g.param_kind == "pixel" and d.param_kind == "vector"


def test_daf_param_features():
    from gentp_cli.models.daf import PARAM_CENTRE, param_features
    p = torch.tensor([[0.3, -0.2, 0.1], list(PARAM_CENTRE)])
    assert torch.equal(param_features(p, 0), p)                                  # the paper's input, unchanged
    f = param_features(p, 4)
    assert f.shape == (2, 3 + 6 * 4)
    assert torch.allclose(f[1], torch.cat([torch.zeros(15), torch.ones(12)]))      # the centre: sin 0, cos 1
    # a point 15 cm away differs in the highest frequencies by far more than in the raw coordinates
    q = p[:1] + torch.tensor([[0.15, 0.0, 0.0]])
    assert (param_features(q, 4) - param_features(p[:1], 4)).abs().max() > 0.9


def test_daf_with_fourier_parameter_builds_runs_and_round_trips(tmp_path):
    from gentp_cli.train.checkpoint import load_model
    from gentp_cli.train.config import TransitionConfig
    from safetensors.torch import save_file
    cfg = MODEL_PRESETS["debug"].with_overrides(input_size=16, max_objects=K)
    tcfg = TRANSITION_PRESETS["debug"].with_overrides(param_freqs=3)
    rep = Representation(cfg)
    d = DAFModel(rep, tcfg)
    x = rep.encode(_batch())
    skill, target = torch.tensor([0, 2]), torch.tensor([1, 3])
    a, b = torch.tensor([[0.1, 0.3, 0.05]] * 2), torch.tensor([[0.1, -0.3, 0.05]] * 2)
    assert not torch.allclose(d.transition(x, skill, target, a), d.transition(x, skill, target, b))
    assert TransitionConfig.from_dict({k: v for k, v in tcfg.to_dict().items() if k != "param_freqs"}).param_freqs == 0
    save_file(d.state_dict(), tmp_path / "m.safetensors")
    e = DAFModel(Representation(cfg), tcfg)
    load_model(tmp_path / "m.safetensors", e)
    assert torch.allclose(e.feasibility(x, skill, target, a), d.feasibility(x, skill, target, a))


def _toy_frames(n=4, N=4, H=64, seed=0):
    """n frames of N coloured squares with fixed random labels."""
    rng = np.random.default_rng(seed)
    rgb = np.zeros((n, H, H, 3), np.uint8)
    masks = np.zeros((n, N, H, H), bool)
    for f in range(n):
        for i in range(N):
            r, c = rng.integers(0, H - 16, 2)
            masks[f, i, r:r + 16, c:c + 16] = True
            rgb[f][masks[f, i]] = rng.integers(0, 255, 3)
    unary = rng.integers(0, 2, (n, N, U)).astype(np.int8)
    binary = rng.integers(0, 2, (n, N, N, BN)).astype(np.int8)
    for i in range(N):
        binary[:, i, i] = -1
    return frames_from_arrays(rgb, np.ones((n, H, H), np.float32), masks, unary, binary, 16, 6)


def _fit_toy(b: dict[str, torch.Tensor], seed: int, steps: int) -> Representation:
    """A debug representation (seeded) after ``steps`` Adam steps of symbol + mask loss on batch b."""
    torch.manual_seed(seed)
    rep = Representation(MODEL_PRESETS["debug"].with_overrides(input_size=16, max_objects=6))
    opt = torch.optim.Adam(rep.parameters(), lr=3e-3)
    for _ in range(steps):
        x = rep.encode(b)
        loss = symbol_loss(*rep.decode_symbols(x), b) + seg_loss(rep.decode_mask(x), b["masks"], b["valid"])
        opt.zero_grad()
        loss.backward()
        opt.step()
    return rep


def test_overfit_tiny_set_reaches_full_accuracy():
    frames = _toy_frames()
    b = frames.batch(torch.arange(len(frames)))
    rep = _fit_toy(b, 0, 120)
    with torch.no_grad():
        x = rep.encode(b)
        c = PredicateCounter()
        c.update(*rep.decode_symbols(x), b)
        iou = IoUMeter()
        iou.update(rep.decode_mask(x), b["masks"], b["valid"])
    s = c.summary()
    assert s["acc_all"] >= 0.99, s
    assert iou.value() > 0.5


def test_training_steps_are_bitwise_deterministic_for_a_seed():
    """Same seed, same data -> the very same weights after a few Adam steps (the channels-last
    decoders included): a rerun of a training command reproduces its checkpoint."""
    frames = _toy_frames()
    b = frames.batch(torch.arange(len(frames)))
    a, again, other = (_fit_toy(b, seed, 4).state_dict() for seed in (0, 0, 1))
    assert all(torch.equal(a[k], again[k]) for k in a)
    assert not all(torch.equal(a[k], other[k]) for k in a)


def test_change_loss_reads_only_the_atoms_a_step_changes():
    frames = _toy_frames()
    prev, nxt = frames.batch(torch.tensor([0])), frames.batch(torch.tensor([0]))
    U, BN = len(UNARY), len(BINARY)
    unary, binary = torch.zeros(1, 6, U), torch.zeros(1, 6, 6, BN)
    assert change_loss(unary, binary, prev, nxt).item() == 0.0            # nothing changes: no term
    nxt = {**nxt, "unary": prev["unary"].clone()}
    nxt["unary"][0, 1, 0] = 1 - prev["unary"][0, 1, 0]                    # one atom flips
    right, wrong = unary.clone(), unary.clone()
    right[0, 1, 0] = 8.0 if nxt["unary"][0, 1, 0] == 1 else -8.0
    wrong[0, 1, 0] = -right[0, 1, 0]
    assert change_loss(right, binary, prev, nxt).item() < 1e-3
    assert change_loss(wrong, binary, prev, nxt).item() > 7.0
    assert change_loss(unary, binary, prev, nxt).item() == pytest.approx(np.log(2), rel=1e-4)
    wrong[0, 2] = 50.0                                                    # unchanged atoms are not read
    assert change_loss(wrong, binary, prev, nxt).item() == pytest.approx(change_loss(-right, binary, prev, nxt).item())


def test_false_changes_add_the_atoms_predicted_to_change_that_did_not():
    """A place on the microwave's roof leaves Inside false: predicting it true costs nothing in the
    changed-atom term unless --false-changes puts the atoms the model changes wrongly in it."""
    frames = _toy_frames()
    prev = frames.batch(torch.tensor([0]))
    nxt = {**prev, "unary": prev["unary"].clone(), "binary": prev["binary"].clone()}    # nothing changes

    def agreeing(labels: torch.Tensor) -> torch.Tensor:                 # logits that predict no change
        return torch.where(labels > 0, 8.0, -8.0)
    unary, binary = agreeing(prev["unary"]), agreeing(prev["binary"])
    assert change_loss(unary, binary, prev, nxt, false_changes=1.0).item() < 1e-3
    i, j = (tuple(k.tolist()) for k in torch.nonzero(prev["binary"][0] == 0)[:2])
    binary[(0, *i)] = 8.0                                               # predicts a change that did not happen
    assert change_loss(unary, binary, prev, nxt).item() == 0.0
    assert change_loss(unary, binary, prev, nxt, false_changes=1.0).item() > 7.0
    nxt["binary"][(0, *j)] = 1 - prev["binary"][(0, *j)]                 # a real change, predicted right
    binary[(0, *j)] = 8.0 if nxt["binary"][(0, *j)] == 1 else -8.0
    full, light = (change_loss(unary, binary, prev, nxt, false_changes=w).item() for w in (1.0, 0.25))
    assert full == pytest.approx(8.0 / 2, rel=1e-2) and light == pytest.approx(0.25 * 8.0 / 1.25, rel=1e-2)
