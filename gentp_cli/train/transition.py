"""``gentp train transition``: Ours (f_aff + f_trans) and the baselines on exploration data (Sec. III-C).

Methods (:data:`~gentp_cli.train.config.METHODS`):

* ``ours``: the hybrid representation from ``--rep``, **frozen**; loss over L-step autoregressive
  rollouts of trajectory windows: L_reg (L2 to f_enc of the next observation) + predicate
  alignment through frozen f_syb + mask alignment through frozen f_seg (+ ``--change-weight``
  times the alignment on the atoms each step changes, beyond the paper; on in debug and small).
* ``ours-no-seg``: the same on a ``--no-seg`` representation, without mask alignment (and the
  effect map is unmasked, as there is no f_seg).
* ``ours-no-pre``: the same model with f_enc, f_syb and f_seg trained from scratch on the
  exploration frames (their labels and masks), jointly with the transition; L_reg's target is
  detached so the embedding cannot collapse, and the alignment passes through f_syb and f_seg
  without training them (:meth:`~gentp_cli.models.representation.Representation.decoders_frozen`).
* ``daf`` / ``daf-no-pre``: :class:`~gentp_cli.models.daf.DAFModel` (skill, target and 3D point
  as a vector; dynamics MLP + feasibility head), aligned through f_syb only, on the frozen
  representation / trained from scratch (encoder and f_syb).

Validation on the held-out last trajectories: predicate accuracy of the decoded prediction
after one step (from the true observation) and over the whole trajectory rolled out
autoregressively from its first observation, and the 1-step accuracy on the atoms each step
changes; the best epoch maximises their sum (:func:`selection_score`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F

from ..data.schema import SKILLS
from ..errors import UserError
from ..models.daf import DAFModel
from ..models.representation import Representation
from ..models.transition import GroundedTransition
from .checkpoint import MODEL, data_ref, held_tilt_of, load_model, model_digest, read_config, vocabulary
from .config import ModelConfig, TransitionConfig, check_method
from .device import setup_device
from .frames import TrajectorySet, encode_states, load_trajectories, open_checked
from .loop import Fit, fit
from .losses import change_loss, reg_loss, seg_loss, symbol_loss
from .metrics import ChangeMeter, PredicateCounter
from .distributed import is_main
from .pretrain import _recorder, representation_loss

PRETRAINED = {"ours": ("hybrid",), "ours-no-seg": ("no-seg",), "daf": ("hybrid", "no-seg")}


@dataclass(frozen=True)
class TransitionRun:
    """Method, data, representation checkpoint and output folder."""

    method: str
    data: Path
    out: Path
    rep: Path | None = None
    preset: str = "debug"
    resume: bool = False


def load_frozen_representation(rep_path: Path, methods: tuple[str, ...] | None = None,
                               purpose: str = "here") -> tuple[Representation, dict]:
    """A `gentp train pretrain` checkpoint (of one of ``methods``), loaded and frozen; with its config."""
    rc = read_config(rep_path, "representation", methods, purpose)
    rep = Representation(ModelConfig.from_dict(rc["model"]))
    load_model(Path(rep_path) / MODEL, rep)
    rep.requires_grad_(False)
    return rep, rc


#: Offset of the seed that initialises a no-pre method's fresh representation, so that its stream
#: differs from the one the transition heads draw from (``--seed`` itself).
REP_INIT_SEED = 7_919


def build_representation(method: str, rep_path: Path | None, preset_model: ModelConfig,
                         seed: int = 0) -> tuple[Representation, dict | None]:
    """The representation of ``method``: loaded and frozen from ``rep_path``, or fresh (no-pre),
    initialised from ``seed`` on a forked torch RNG (the global one is left as it was: a process
    starts with a random one, which left the w.o. pre encoders unseeded before the fifty-second session)."""
    if method in PRETRAINED:
        if rep_path is None:
            raise UserError(f"method '{method}' needs --rep (a checkpoint of `gentp train pretrain`)")
        return load_frozen_representation(rep_path, PRETRAINED[method], f"for --method {method}")
    mc = ModelConfig.from_dict(read_config(rep_path, "representation")["model"]) if rep_path else preset_model
    seg = method == "ours-no-pre"
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(REP_INIT_SEED + seed)
        return Representation(ModelConfig.from_dict({**mc.to_dict(), "seg": seg})), None


def build_model(method: str, rep: Representation, cfg: TransitionConfig) -> torch.nn.Module:
    """GroundedTransition for the ours* methods, DAFModel for daf*."""
    return DAFModel(rep, cfg) if method.startswith("daf") else GroundedTransition(rep, cfg)


def _param(model, acts: dict[str, torch.Tensor], t: int) -> torch.Tensor:
    return acts["pixel"][:, t] if model.param_kind == "pixel" else acts["point"][:, t]


def rollout_loss(model, frames: list[dict], acts: dict[str, torch.Tensor], cfg: TransitionConfig,
                 frozen: bool, xs: list[torch.Tensor] | None = None) -> dict[str, torch.Tensor]:
    """Losses of one batch of windows: L frame batches + 1, actions (W, L). ``xs`` (L + 1 tensors
    (W, K, D)): the frames' embeddings when the representation is frozen and they are cached."""
    rep = model.rep
    if xs is None:
        with torch.set_grad_enabled(not frozen):
            xs = [rep.encode(f) for f in frames]
    out: dict[str, torch.Tensor] = {}
    if not frozen:
        w = cfg.seg_weight if rep.seg is not None else 0.0
        out["rep"] = sum(representation_loss(rep, f, w, x)["loss"] for f, x in zip(frames, xs)) / len(frames)
    terms = {"reg": 0.0, "syb": 0.0, "chg": 0.0, "seg": 0.0, "feas": 0.0}
    with rep.decoders_frozen():
        _rollout_terms(model, frames, acts, cfg, xs, terms)
    L = len(frames) - 1
    for k, v in terms.items():
        if torch.is_tensor(v):
            out[k] = v / L
    out["loss"] = (cfg.reg_weight * out["reg"] + cfg.syb_weight * out["syb"] + cfg.seg_weight * out.get("seg", 0.0)
                   + cfg.change_weight * out.get("chg", 0.0) + cfg.feas_weight * out.get("feas", 0.0)
                   + out.get("rep", 0.0))
    return out


def _rollout_terms(model, frames: list[dict], acts: dict[str, torch.Tensor], cfg: TransitionConfig,
                   xs: list[torch.Tensor], terms: dict) -> None:
    """Roll the window out from xs[0] (W, K, D), adding each step's L_reg, predicate, changed-atom,
    mask and (DAF) feasibility loss into ``terms``."""
    rep, x = model.rep, xs[0]
    for t in range(len(frames) - 1):
        sk, tg, prm, nxt = acts["skill"][:, t], acts["target"][:, t], _param(model, acts, t), frames[t + 1]
        if isinstance(model, DAFModel):
            feas = model.feasibility(x, sk, tg, prm)
            terms["feas"] = terms["feas"] + F.binary_cross_entropy_with_logits(feas, acts["success"][:, t].float())
        x = model.transition(x, sk, tg, prm, frames[t]["valid"])
        terms["reg"] = terms["reg"] + reg_loss(x, xs[t + 1].detach(), nxt["valid"])
        symbols = rep.decode_symbols(x)
        terms["syb"] = terms["syb"] + symbol_loss(*symbols, nxt)
        if cfg.change_weight > 0:
            terms["chg"] = terms["chg"] + change_loss(*symbols, frames[t], nxt, cfg.false_changes)
        if rep.seg is not None and not isinstance(model, DAFModel):
            terms["seg"] = terms["seg"] + seg_loss(rep.decode_mask(x, nxt["valid"]), nxt["masks"], nxt["valid"])


@torch.no_grad()
def evaluate_trajectories(model, trajs: TrajectorySet, ids: np.ndarray, device,
                          cache: torch.Tensor | None = None) -> dict[str, float]:
    """1-step and multi-step predicate accuracy/F1 over trajectories ``ids`` (``cache``: the
    states' embeddings (S, K, D) of a frozen encoder, else each frame is encoded)."""
    model.eval()
    one, multi, changed = PredicateCounter(), PredicateCounter(), ChangeMeter()
    for i in ids:
        T = int(trajs.length[i])
        win = np.asarray([[i, 0]])
        frames, acts = trajs.window_batch(win, T, device)
        xs = ([model.encode(f) for f in frames] if cache is None
              else [cache[j][None] for j in trajs.window_states(win, T)[0]])
        x_roll = xs[0]
        for t in range(T):
            args = (acts["skill"][:, t], acts["target"][:, t], _param(model, acts, t))
            pred = model.decode_symbols(model.transition(xs[t], *args, frames[t]["valid"]))
            one.update(*pred, frames[t + 1])
            changed.update(*pred, frames[t], frames[t + 1])
            x_roll = model.transition(x_roll, *args, frames[t]["valid"])
            multi.update(*model.decode_symbols(x_roll), frames[t + 1])
    a, b = one.summary(), multi.summary()
    return {**{f"1step/{k}": v for k, v in a.items()}, **{f"multistep/{k}": v for k, v in b.items()},
            "pred_acc_1step": a["acc"], "pred_acc_multistep": b["acc"], "changed_acc_1step": changed.value()}


def selection_score(m: dict[str, float]) -> float:
    """What the best epoch maximises on the validation trajectories: 1-step plus multi-step predicate
    accuracy plus the accuracy on the atoms each step changes (0 when none changes). The plain
    accuracies are nearly all atoms no step changes: the chain's Ours on Rearrangement scored 1.937 by
    them after epoch 1 and after epoch 8 (0.0004 apart) and kept epoch 1, whose changed atoms were
    0.876 right against 0.90-0.96 later (thirty-second session)."""
    changed = m["changed_acc_1step"]
    return m["pred_acc_1step"] + m["pred_acc_multistep"] + (0.0 if math.isnan(changed) else changed)


def check_same_tilt(rep_cfg: dict | None, run: TransitionRun, want: float) -> None:
    """UserError when the frozen representation was pretrained on frames rendered with another
    gen-data --held-tilt than the exploration data's (``want``; it would read held objects it never saw)."""
    if rep_cfg is None:
        return
    have = held_tilt_of(rep_cfg)
    if want != have:
        raise UserError(f"--rep {run.rep} was pretrained on frames with --held-tilt {have} but --data {run.data} "
                        f"was explored with --held-tilt {want}; use a representation pretrained with {want}")


def run_transition(model_cfg: ModelConfig, cfg: TransitionConfig, run: TransitionRun) -> dict[str, Any]:
    """Train one method's transition model; writes the checkpoint folder ``run.out``; returns the
    best epoch's metrics."""
    check_method(run.method)
    cfg.validate()
    model_cfg.validate()
    if cfg.map_size < 4 or cfg.map_size & (cfg.map_size - 1):
        raise UserError(f"--map-size must be a power of two of at least 4 (got {cfg.map_size})")
    device = setup_device(cfg.device, cfg.threads)
    ds = open_checked(run.data, "explore")
    rep, rep_cfg = build_representation(run.method, run.rep, model_cfg, cfg.seed)
    check_same_tilt(rep_cfg, run, float(ds.config.get("held_tilt", 0.0)))
    trajs = load_trajectories(ds, rep.cfg.input_size, rep.cfg.max_objects, cfg.per_layout)
    n_val = int(round(cfg.val_fraction * len(trajs))) if len(trajs) > 1 else 0
    train_ids, val_ids = np.arange(len(trajs) - n_val), np.arange(len(trajs) - n_val, len(trajs))
    val_ids = val_ids if len(val_ids) else train_ids
    windows = trajs.windows(cfg.rollout, train_ids)
    torch.manual_seed(cfg.seed)
    model = build_model(run.method, rep, cfg).to(device)
    frozen = rep_cfg is not None
    cache = encode_states(model.encode, trajs.states, device) if frozen else None
    opt = torch.optim.Adam([p for p in model.parameters() if p.requires_grad], lr=cfg.lr)
    config = {"kind": "transition", "method": run.method, "preset": run.preset, "model": rep.cfg.to_dict(),
              "train": cfg.to_dict(), "vocabulary": vocabulary(), "data": data_ref(run.data),
              "representation": {"path": str(run.rep), "method": rep_cfg["method"],
                                 "model_sha256": model_digest(Path(run.rep))} if rep_cfg else None,
              "val_trajectories": [int(i) for i in val_ids], "frozen_representation": frozen,
              "task": _data_task(run.data)}
    recorder = _recorder(cfg.record and is_main(), run.out)

    def step(idx: torch.Tensor) -> dict[str, torch.Tensor]:
        win = windows[idx.numpy()]
        frames, acts = trajs.window_batch(win, cfg.rollout, device)
        xs = None if cache is None else list(cache[torch.from_numpy(trajs.window_states(win, cfg.rollout))].unbind(1))
        return rollout_loss(model, frames, acts, cfg, frozen, xs)

    def evaluate(epoch: int) -> tuple[dict[str, Any], float]:
        m = evaluate_trajectories(model, trajs, val_ids, device, cache)
        if recorder is not None and isinstance(model, GroundedTransition):
            recorder.effect_maps(epoch + 1, _sample_maps(model, trajs, int(val_ids[0]), device))
        return m, selection_score(m)

    try:
        best, _ = fit(Fit(Path(run.out), model, opt, cfg.epochs, len(windows), cfg.batch_size, cfg.seed, step,
                          evaluate, config, run.resume, recorder, run.method, cfg.grad_clip))
    finally:
        if recorder is not None:
            recorder.close()
    return best


@torch.no_grad()
def _sample_maps(model: GroundedTransition, trajs: TrajectorySet, i: int, device) -> dict[str, np.ndarray]:
    frames, acts = trajs.window_batch(np.asarray([[i, 0]]), 1, device)
    x = model.encode(frames[0])
    x_t = x[:, int(acts["target"][0, 0])]
    return {s: model.effect_map(torch.tensor([k], device=device), x_t)[0].cpu().numpy() for k, s in enumerate(SKILLS)}


def _data_task(root: Path) -> str | None:
    """The task an exploration dataset was collected on (from its manifest), stored with the
    checkpoint so the planner can check it without the dataset."""
    import json
    try:
        m = json.loads((Path(root) / "manifest.json").read_text())
    except (OSError, ValueError):
        return None
    return m.get("task") or (m.get("config") or {}).get("task")
