"""Load a transition checkpoint for a task and plan from one observation (Alg. 2 over Alg. 1)."""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import click
import numpy as np
import torch

from ..data.schema import SKILLS
from ..errors import UserError
from ..models.daf import DAFModel
from ..sim.camera import project
from ..symbols import Goal
from ..train.checkpoint import MODEL, data_content_sha256, held_tilt_of, load_model, read_config
from ..train.config import METHODS, ModelConfig, TransitionConfig
from .effects import fit as fit_effects
from .frame import Bystanders, fit as fit_frame
from .hand import with_hand_state, with_held_object
from .invariants import Invariants
from .preconditions import Preconditions
from .preconditions import fit as fit_preconditions
from .observe import frame_batch
from .sampler import DAFSampler, GroundedSampler, SamplerConfig
from .search import SearchResult, bfs
from .symbolic import GoalMask, fixture_atoms, flatten, state_key, true_atoms, truth_and_confidence


@dataclass
class LoadedModel:
    model: torch.nn.Module
    method: str
    config: dict
    path: Path
    preconditions: Preconditions | None = None
    """Read off the model's exploration data (None when that data is not on disk)."""
    data_root: Path | None = None
    """The exploration data the model was trained on, when it is on disk unchanged."""
    frame: Bystanders | None = None
    """The frame axioms' counts read off the model's exploration data at load (plan/frame.py: which
    bystander atoms, target atoms and target relations keep their parent's value; None when that
    data is not on disk)."""
    held_tilt: float = 0.0
    """gen-data --held-tilt of the model's data: the env that executes its plans must turn the hand
    the same way, or the frames it plans from are not the frames it learned."""
    _effects: dict = field(default_factory=dict, repr=False)

    def effects(self, names: Sequence[str]) -> np.ndarray | None:
        """(S * n, A) bool: may each (skill, target) change each atom over ``names``, read off the
        model's exploration data (plan/effects.py; cached); None when that data is not on disk."""
        if self.data_root is None:
            return None
        key = tuple(names)
        if key not in self._effects:
            self._effects[key] = fit_effects(self.data_root, names).may_change()
        return self._effects[key]


def verified_data_root(cfg: dict, path: Path) -> Path | None:
    """The exploration data a checkpoint was trained on; None (and a one-line note on stderr) when
    that data is not on disk or is not the data it was trained on."""
    ref = cfg.get("data") or {}
    root = Path(ref.get("root") or "")
    if not ref.get("root") or not (root / "manifest.json").is_file():
        why = "is not on disk"
    elif ref.get("content_sha256") not in (None, "missing") and data_content_sha256(root) != ref["content_sha256"]:
        why = "has changed since training"
    else:
        return root
    click.echo(f"note: the exploration data of {path} ({ref.get('root')}) {why}; planning without skill "
               f"preconditions, effects and frame axioms", err=True)
    return None


def _trained_task(cfg: dict) -> str | None:
    """The task of the exploration data a checkpoint was trained on (None when unknown)."""
    if cfg.get("task"):
        return cfg["task"]
    root = (cfg.get("data") or {}).get("root")
    man = Path(root) / "manifest.json" if root else None
    if man is None or not man.is_file():
        return None
    try:
        m = json.loads(man.read_text())
    except (OSError, json.JSONDecodeError):
        return None
    return m.get("task") or (m.get("config") or {}).get("task")


def load_planner_model(path: Path, task: str, n_names: int) -> LoadedModel:
    """A transition checkpoint, checked against the task; UserError when it does not fit."""
    cfg = read_config(Path(path), "transition", METHODS, "for planning")
    trained = _trained_task(cfg)
    if trained is not None and trained != task:
        from ..sim.spec import list_specs, load_spec
        if trained not in list_specs() or load_spec(trained).names != load_spec(task).names:
            raise UserError(f"checkpoint {path} was trained on task '{trained}' exploration data, whose objects "
                            f"differ from task '{task}'; plan with a model of a task sharing its environment")
    mc, tc = ModelConfig.from_dict(cfg["model"]), TransitionConfig.from_dict(cfg["train"])
    if n_names > mc.max_objects:
        raise UserError(f"task '{task}' has {n_names} names but checkpoint {path} has {mc.max_objects} slots")
    from ..models.representation import Representation
    from ..train.transition import build_model
    model = build_model(cfg["method"], Representation(mc), tc)
    load_model(Path(path) / MODEL, model)
    model.eval()
    root, tilt = verified_data_root(cfg, Path(path)), held_tilt_of(cfg)
    if root is None:
        return LoadedModel(model, cfg["method"], cfg, Path(path), held_tilt=tilt)
    return LoadedModel(model, cfg["method"], cfg, Path(path), fit_preconditions(root), root, fit_frame(root),
                       held_tilt=tilt)


def make_sampler(lm: LoadedModel, n: int, cfg: SamplerConfig, frame, names: Sequence[str], seed: int):
    """The method's Alg. 1 sampler (DAF: sampled points; Ours: the pixel map)."""
    if isinstance(lm.model, DAFModel):
        return DAFSampler(lm.model, n, SKILLS, cfg, frame, names, seed)
    return GroundedSampler(lm.model, n, SKILLS, cfg)


@dataclass(frozen=True)
class SearchConfig:
    """Alg. 2 options."""

    max_depth: int = 4
    """Most skills in a plan."""
    merge: bool = True
    """Do not expand a predicted symbolic state reached at the same or a smaller depth again."""
    time_limit: float = 1000.0
    """Seconds after which the search stops and says so (the paper's 1000 s)."""
    beam: int = 0
    """Keep only this many nodes per search level, those satisfying most of the goal, then the most
    confident (0: all, the paper's BFS)."""
    bound: bool = True
    """Branch and bound: skip the nodes that cannot beat the goal plan already found (the same plan,
    fewer nodes; plan/search.py)."""
    batch: int = 16
    """Nodes of a search level expanded in one batch of forward passes (the same plans; fewer, larger
    passes: plan/search.py)."""
    narrow: bool = True
    """At the last level evaluate only the (skill, target) pairs whose candidates may satisfy the
    goal -- not those that copy a false goal atom from their node (frame axioms, effects) -- the same
    plans and partial plans, fewer model calls (plan/search.py). Off while the search tree is kept
    (``gentp plan --record``), so that the tree and the skill-effect maps hold every candidate."""
    lookahead: bool = True
    """With ``narrow``, at every level skip the pairs whose candidates cannot reach the goal in the
    steps left -- they copy false goal atoms that too few later targets could change (frame axioms;
    plan/reach.py); plans as without it, but merge keeps for a state only nodes that can still reach
    the goal (plan/search.py)."""


@torch.no_grad()
def encode_root(lm: LoadedModel, frame, names: Sequence[str], scfg: SamplerConfig, seed: int = 0,
                n_roles: int | None = None, avoid: Sequence[tuple[str, str, Sequence[int]]] = (),
                avoid_radius: float = 0.0, holding: bool | None = None
                ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, Any]:
    """Encode ``frame`` and set up the sampler for searching from it: (x (1, K, D), root truth (1, A),
    root confidence (1,), the configured sampler).

    ``names`` are the task's roles then its fixtures; with ``n_roles`` (the number of roles) and
    ``scfg.static_fixtures`` the atoms between fixtures keep their observed values in every node.
    ``avoid``: (skill, target name, pixel) where a skill failed in this episode; at the root their
    parameters within ``avoid_radius`` pixels are left out (:meth:`~.sampler._Base.avoid_at_root`).
    ``holding``: whether the gripper holds something when ``frame`` was taken (plan/hand.py
    ``grasp_state``; None: not known), read with ``scfg.hand_state`` and ``scfg.hand_full``."""
    rc = lm.model.rep.cfg
    x = lm.model.encode(frame_batch(frame, names, rc.input_size, rc.max_objects))
    n = len(names)
    logits = flatten(*lm.model.decode_symbols(x), n)
    if scfg.hand_state:
        logits = with_hand_state(logits, n, holding)
    if scfg.hand_full:
        logits = with_held_object(logits, n, holding, n_roles)
    truth, conf = truth_and_confidence(logits)
    sampler = make_sampler(lm, n, scfg, frame, names, seed)
    if scfg.hand_state or scfg.hand_full:
        sampler.read_as(x, logits)
    if scfg.pixel_choice == "region":
        sampler.see(frame)
    if scfg.observed_masks and isinstance(sampler, GroundedSampler):
        sampler.observe(x, frame, names, n_roles)
    if scfg.static_fixtures and n_roles is not None:
        sampler.hold_static(torch.from_numpy(fixture_atoms(names, n_roles)), logits[0])
    if scfg.invariants:
        sampler.require(Invariants.build(n, n_roles))
    if scfg.preconditions and lm.preconditions is not None and n_roles is not None:
        sampler.require_preconditions(lm.preconditions, np.arange(n) >= n_roles)
    if scfg.effects and (may_change := lm.effects(names[:n])) is not None:
        sampler.require_effects(may_change)
    if scfg.frame and lm.frame is not None:
        sampler.require_frame(lm.frame.hold(), lm.frame.hold_own() if scfg.target_frame else None,
                              lm.frame.hold_pairs() if scfg.target_pairs else None,
                              lm.frame.hold_held() if scfg.held_pairs else None)
    if avoid:
        sampler.avoid_at_root(x, [(k, list(names).index(t), p) for k, t, p in avoid if t in names], avoid_radius)
    return x, truth, conf, sampler


def plan_from_frame(lm: LoadedModel, frame, names: Sequence[str], goal: Goal, scfg: SamplerConfig,
                    search: SearchConfig, seed: int = 0, keep_tree: bool = False,
                    n_roles: int | None = None, avoid: Sequence[tuple[str, str, Sequence[int]]] = (),
                    avoid_radius: float = 0.0, holding: bool | None = None) -> tuple[SearchResult, dict]:
    """Encode ``frame`` (:func:`encode_root`, with ``avoid`` and ``holding``), search; returns the
    search result and the root's info (symbols, sampler)."""
    t0 = time.perf_counter()
    x, truth, conf, sampler = encode_root(lm, frame, names, scfg, seed, n_roles, avoid, avoid_radius, holding)
    sampler.record_maps = keep_tree
    gm = GoalMask.build(goal, names)
    if scfg.goal_central:
        sampler.require_goal(gm)
    res = bfs(x, state_key(truth[0]), truth[0], gm, sampler, search.max_depth, merge=search.merge,
              time_limit=search.time_limit, keep_tree=keep_tree, beam=search.beam, progress=gm.progress,
              bound=search.bound, batch=search.batch, toward=gm if search.narrow and not keep_tree else None,
              lookahead=search.lookahead)
    res.seconds = time.perf_counter() - t0
    return res, {"root_atoms": true_atoms(truth[0], names), "root_confidence": float(conf[0]), "sampler": sampler}


def step_rows(res: SearchResult, names: Sequence[str], frame, param_kind: str) -> list[dict[str, Any]]:
    """The plan as table rows: step, skill, target, pixel, 3D point, confidence, predicted state."""
    rows, acc = [], 1.0
    for i, c in enumerate(res.plan, start=1):
        acc *= c.confidence
        if param_kind == "pixel":
            pixel = [int(c.param[0]), int(c.param[1])]
            point = _point(frame, pixel)
        else:
            point = [float(v) for v in c.param]
            pixel = nearest_pixel(frame, point)
        rows.append({"step": i, "skill": c.skill, "target": names[c.target], "pixel": pixel, "point": point,
                     "confidence": c.confidence, "accumulated": acc,
                     "predicted": true_atoms(np.asarray(c.symbols), names)})
    return rows


def _point(frame, pixel) -> list[float] | None:
    r, c = pixel
    if not frame.depth[r, c] > 0:
        return None
    return [float(v) for v in frame.pixel_to_world((r, c))]


def nearest_pixel(frame, point: Sequence[float]) -> list[int]:
    """A 3D point -> the nearest pixel (row, col) of the frame (clamped to the image)."""
    rc = project(np.asarray([point], dtype=np.float64), frame.K, frame.extrinsic)[0]
    h, w = frame.shape
    return [int(np.clip(round(rc[0]), 0, h - 1)), int(np.clip(round(rc[1]), 0, w - 1))]
