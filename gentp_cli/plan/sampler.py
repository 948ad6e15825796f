"""Alg. 1: the next-state candidates of one search node, for Ours and for the DAF baselines.

Both samplers evaluate, for every skill and every target slot (the task's roles and fixtures),
a set of skill parameters in **one batched forward pass per node** (chunks of ``chunk`` rows),
decode the predicted symbols and, for every (skill, target), keep one parameter per unique
predicted symbolic state (``pixelwise=True``: keep every parameter).

* Per (skill, target, predicted state) the parameter kept is the most confident one (the paper),
  or with ``pixel_choice="central"`` the one nearest the middle of the parameters that predict
  that state: the farthest from where the predicted outcome changes, so the most robust to the
  map's coarseness and to execution error (a place at a sink's far rim is unreachable, one at a
  stove's edge drops the object off it). With ``pixel_choice="region"`` (the default) only the rows
  on the surface patch, linked in 3D through the frame's depth, of the state's most confident row
  count for that middle (plan/regions.py: a state predicted on a microwave's roof and on its floor
  is otherwise placed on the edge between them). After :meth:`_Base.require_goal`
  (``SamplerConfig.goal_central``) the rows of a (skill, target) whose state satisfies the goal count
  as one state for that choice.
* :class:`GroundedSampler` (Ours): the parameters are the cells of the skill-effect map where the
  predicted target mask f_seg(x_target) > ``threshold`` (every cell without f_seg). To bound the
  cost, at most ``max_pixels`` cells per (skill, target) are kept, evenly spaced in raster order
  (a stride); ``pixelwise`` keeps them all. When no cell passes the threshold the single most
  probable cell is used, so a weak mask never silently drops a target. Score = symbolic confidence.
  With :meth:`GroundedSampler.observe` (``SamplerConfig.observed_masks``) the cells come from the
  observed segmentation instead where it is known to hold: every name at the root, fixtures at
  every depth, and an object whose predicted mask is centred where it was observed (a model
  without f_seg gets no observed masks: they would stand in for the f_seg it lacks).
  Symbols are decoded on the task's n slots only (the binary heads cost n^2 pairs, not K^2).
* Atoms between two fixtures are decoded as in the observed state when :meth:`_Base.hold_static`
  was called (``SamplerConfig.static_fixtures``, both samplers alike).
* After :meth:`_Base.require` (``SamplerConfig.invariants``, both samplers alike) every predicted
  state is decoded as the most likely one satisfying the physical invariants
  (:meth:`gentp_cli.plan.invariants.Invariants.project`); ``repaired`` counts the rows it changed.
* After :meth:`_Base.require_preconditions` (``SamplerConfig.preconditions``) a (skill, target) that
  the exploration data says never succeeds with the node's predicted hand (nothing held, the target
  held, another name held; :mod:`gentp_cli.plan.preconditions`) is not evaluated at all.
* After :meth:`_Base.require_effects` (``SamplerConfig.effects``, both samplers alike) an atom that
  at most 1% of the exploration data's steps with the expanded (skill, target) changed is decoded as in
  the parent node (:mod:`gentp_cli.plan.effects`); the decoded logits travel with the state.
* After :meth:`_Base.require_frame` (``SamplerConfig.frame``, both samplers alike) an atom none of whose
  names is the expanded target or a name the node holds keeps its parent's value where the exploration
  data says the skill leaves such atoms alone (:mod:`gentp_cli.plan.frame`); the logits travel likewise.
* ``expand_many(nodes, toward=goal, left=k)`` skips the (skill, target) pairs none of whose candidates
  could satisfy the goal within k steps: at the search's last level (k = 1) those that copy a false
  atom of a positive goal literal from their node (effects or frame axioms), earlier those that copy
  false goal atoms k - 1 later targets cannot cover (:meth:`_Base.reachable`, plan/reach.py).
* :class:`DAFSampler`: no pixel map; ``max_pixels`` parameters per (skill, target) are sampled
  once per plan (seeded) from the target's **true** mask in the observed frame and back-projected
  to 3D points with the frame's depth -- the same proposal the exploration data used, and the same
  number of model evaluations per node as Ours. Score = confidence x sigmoid(feasibility).
* After :meth:`_Base.avoid_at_root` (``--retries``, plan/closed_loop.py) the search's root leaves out,
  for a (skill, target), the parameters whose pixel lies within a radius of one where that skill
  already failed on that target in this episode (both samplers alike; Ours then falls back to the
  cells half inside, then touching, the observed mask; every parameter stays when all would go).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import torch

from ..data.schema import SKILLS
from ..models.observation import map_to_pixel
from ..models.transition import infer_valid
from ..sim.camera import backproject
from ..symbols import BINARY, UNARY
from .frame import carried_names, held_masks, node_apart, pair_masks
from .invariants import Invariants
from .preconditions import Preconditions
from .reach import LastStep, coverable, finishable
from .regions import region_central_per_key
from .sampler_config import SamplerConfig
from .search import Candidate
from .symbolic import GoalMask, atom_arguments, atom_pairs, flatten, held_names_index, state_keys, truth_and_confidence


def held_names(truth: np.ndarray, n: int) -> np.ndarray:
    """Decoded truth (N, A) of states over n names -> (N, n) bool: which names each state holds."""
    return truth[:, held_names_index(n)]


def far_from(pixels: np.ndarray, bad: np.ndarray, radius: float) -> np.ndarray:
    """(P,) bool: is each (P, 2) pixel farther than ``radius`` from every (B, 2) ``bad`` pixel?"""
    if len(pixels) == 0 or len(bad) == 0:
        return np.ones(len(pixels), dtype=bool)
    d = np.linalg.norm(np.asarray(pixels, dtype=np.float64)[:, None] - np.asarray(bad, dtype=np.float64)[None], axis=-1)
    return d.min(axis=1) > radius


def best_per_key(groups: np.ndarray, keys: Sequence[bytes], scores: np.ndarray) -> list[int]:
    """Rows (P,) with group ids, state keys and scores -> the index of the best row of every
    (group, key), in order of first appearance."""
    best: dict[tuple[int, bytes], int] = {}
    for i, (g, k) in enumerate(zip(groups.tolist(), keys)):
        j = best.get((g, k))
        if j is None or scores[i] > scores[j]:
            best[(g, k)] = i
    return list(best.values())


def central_per_key(groups: np.ndarray, keys: Sequence[bytes], pixels: np.ndarray) -> list[int]:
    """Rows (P,) with group ids, state keys and pixels (P, 2) -> for every (group, key), in order of
    first appearance, the row whose pixel is nearest the mean pixel of the rows sharing it."""
    codes: dict[tuple[int, bytes], int] = {}
    ids = np.array([codes.setdefault(gk, len(codes)) for gk in zip(groups.tolist(), keys)], dtype=np.int64)
    if len(ids) == 0:
        return []
    p = pixels.astype(np.float64)
    count = np.bincount(ids, minlength=len(codes))
    mean = np.stack([np.bincount(ids, p[:, d], len(codes)) for d in range(p.shape[1])], axis=1) / count[:, None]
    dist = ((p - mean[ids]) ** 2).sum(axis=1)
    order = np.lexsort((np.arange(len(ids)), dist, ids))          # by (group, key), nearest, first
    return order[np.r_[True, ids[order][1:] != ids[order][:-1]]].tolist()


class _Base:
    """Shared decoding, grouping and counting; subclasses give the rows of a node."""

    def __init__(self, model, n_names: int, skills: Sequence[str], cfg: SamplerConfig):
        self.model, self.n, self.skills, self.cfg = model, n_names, tuple(skills), cfg
        self.evaluations, self.forward_passes = 0, 0
        self.record_maps, self.maps = False, None
        self.static: tuple[torch.Tensor, torch.Tensor] | None = None
        self.invariants: Invariants | None = None
        self.preconditions: tuple[Preconditions, np.ndarray] | None = None
        self.effects: torch.Tensor | None = None
        self.frame: tuple[torch.Tensor, torch.Tensor] | None = None
        self.frame_own: torch.Tensor | None = None
        self.frame_pairs: torch.Tensor | None = None
        self.frame_held: torch.Tensor | None = None
        self._last: LastStep | None = None             # :meth:`last_step`, built once the rules are set
        self.kept_logits: dict[int, tuple[torch.Tensor, torch.Tensor]] = {}
        self.repaired = 0
        self.goal: GoalMask | None = None
        self.avoid_node: torch.Tensor | None = None
        self.avoided: dict[tuple[int, int], np.ndarray] = {}
        self.avoid_radius = 0.0
        self.cloud: np.ndarray | None = None
        self.patches: dict[bytes, np.ndarray] = {}     # region's surface patches of this frame (plan/regions.py)

    def see(self, frame) -> None:
        """Keep ``frame``'s world point at every pixel (H, W, 3; NaN where the depth is 0): the
        ``region`` pixel choice links candidates by them (plan/regions.py)."""
        h, w = frame.depth.shape
        rc = np.stack(np.meshgrid(np.arange(h), np.arange(w), indexing="ij"), axis=-1).reshape(-1, 2)
        d = frame.depth.reshape(-1)
        pts = backproject(rc, d, frame.K, frame.extrinsic)
        pts[~(d > 0)] = np.nan
        self.cloud = pts.reshape(h, w, 3)
        self.patches = {}

    def points_at(self, pixels: np.ndarray) -> np.ndarray | None:
        """(P, 2) pixels of the frame given to :meth:`see` -> their world points (P, 3); None without it."""
        if self.cloud is None:
            return None
        return self.cloud[pixels[:, 0], pixels[:, 1]]

    def avoid_at_root(self, root: torch.Tensor, failed: Sequence[tuple[str, int, Sequence[int]]],
                      radius: float) -> None:
        """At the node ``root`` (the search's), leave out the parameters of (skill name, target slot)
        whose pixel (row, col) of the 128 frame lies within ``radius`` pixels of one in ``failed`` for
        that pair."""
        self.avoid_node = root
        by_pair: dict[tuple[int, int], list] = {}
        for skill, target, pixel in failed:
            if skill in self.skills:
                by_pair.setdefault((self.skills.index(skill), int(target)), []).append(list(pixel))
        self.avoided = {k: np.asarray(v, dtype=np.float64).reshape(-1, 2) for k, v in by_pair.items()}
        self.avoid_radius = float(radius)

    def allowed(self, s: int, t: int, pixels: np.ndarray, node: torch.Tensor) -> np.ndarray:
        """(P,) bool over the (P, 2) pixels of (skill index s, target slot t) at ``node``: False within
        :meth:`avoid_at_root`'s radius of a failed pixel of the pair at the root; all True elsewhere, and
        when every pixel would go."""
        bad = self.avoided.get((s, t)) if node is self.avoid_node else None
        keep = np.ones(len(pixels), dtype=bool) if bad is None else far_from(pixels, bad, self.avoid_radius)
        return keep if keep.any() else np.ones(len(pixels), dtype=bool)

    def require_goal(self, goal: GoalMask) -> None:
        """Keep one candidate per (skill, target) for all the rows whose state satisfies ``goal``, at
        their central pixel (``SamplerConfig.goal_central``; with ``pixel_choice="central"`` only)."""
        self.goal = goal

    def require(self, invariants: Invariants) -> None:
        """Decode every predicted state as the most likely one that satisfies ``invariants``."""
        self.invariants = invariants

    def require_effects(self, may_change: np.ndarray) -> None:
        """``may_change`` (len(SKILLS) * n, A) bool over (skill, target), skills in :data:`SKILLS`
        order (plan/effects.py): an atom the expanded pair may not change is decoded as in the parent
        node. The decoded logits of every returned candidate are kept with its state, so a kept
        value carries down the whole plan."""
        self._last = None
        m = np.asarray(may_change, dtype=bool).reshape(len(SKILLS), self.n, -1)
        rows = [SKILLS.index(k) for k in self.skills]                   # this sampler's skill order
        self.effects = torch.from_numpy(m[rows].reshape(len(rows) * self.n, -1))

    def require_frame(self, hold: np.ndarray, hold_own: np.ndarray | None = None,
                      hold_pairs: np.ndarray | None = None, hold_held: np.ndarray | None = None) -> None:
        """``hold`` (len(SKILLS), len(PREDICATES)) bool, skills in :data:`SKILLS` order (plan/frame.py):
        the bystander atoms of a held (skill, predicate) are decoded as in the parent node; the decoded
        logits of every returned candidate are kept with its state, as with :meth:`require_effects`.
        ``hold_own`` (len(SKILLS), len(UNARY)) bool: likewise the target's own atoms of a held (skill,
        unary predicate), when the target is not held at the node (the target frame).
        ``hold_pairs`` (len(SKILLS), len(BINARY), 2, 2) bool: likewise the relations between a target
        not held at the node and a name not carried there, per side and value at the node (the
        target-pair frame, :func:`~.frame.pair_masks`).
        ``hold_held`` (len(SKILLS), len(BINARY), 2, 2) bool: likewise the relations between a name held
        at the node and a name apart from the target there (the held-pair frame, :func:`~.frame.held_masks`)."""
        self._last = None
        args, pred = atom_arguments(self.n)
        rows = [SKILLS.index(k) for k in self.skills]
        self.frame = (torch.from_numpy(args).float(), torch.from_numpy(np.asarray(hold, dtype=bool)[rows][:, pred]))
        if hold_own is not None:
            own = np.zeros((len(rows), len(UNARY) + len(BINARY)), dtype=bool)          # (S', predicates)
            own[:, :len(UNARY)] = np.asarray(hold_own, dtype=bool)[rows]                # binary: never kept
            mask = own[:, None, pred] & args.T[None]                                    # (S', n, A)
            self.frame_own = torch.from_numpy(mask.reshape(len(rows) * self.n, -1))
        if hold_pairs is not None:
            self.frame_pairs = torch.from_numpy(pair_masks(hold_pairs, self.n, rows))
        if hold_held is not None:
            self.frame_held = torch.from_numpy(held_masks(hold_held, self.n, rows))

    @property
    def keeps_logits(self) -> bool:
        """Are atoms copied from parent nodes (effects or frame axioms), so that each candidate keeps
        its decoded logits?"""
        return self.effects is not None or self.frame is not None

    def read_as(self, x: torch.Tensor, logits: torch.Tensor) -> None:
        """Read the node x (1, K, D) as the atom logits (1, A) wherever the search reads its atoms
        (the root under ``SamplerConfig.hand_state``: plan/hand.py)."""
        self.kept_logits[id(x)] = (x, logits)

    def node_logits(self, x: torch.Tensor) -> torch.Tensor:
        """x (1, K, D), a node's state -> its (1, A) atom logits (as decoded when it was predicted)."""
        kept = self.kept_logits.get(id(x))
        return kept[1] if kept is not None else self.logits(x[:, :self.n])

    def next_logits(self, x_next: torch.Tensor, carry: tuple[torch.Tensor, torch.Tensor] | None) -> torch.Tensor:
        """x_next (P, n, D) -> (P, A) logits; with ``carry`` = (keep (P, A) bool, parent (P, A) logits)
        the kept atoms are copied from the parent (see :meth:`carry`), and the pair heads run only on
        the pairs of a row with an atom not kept. Decoded ``chunk`` rows at a time (the pair heads'
        hidden layer is (rows, pairs, hidden))."""
        rows = torch.arange(len(x_next)).split(self.cfg.chunk)
        keep = None if carry is None else carry[0]
        logits = torch.cat([self.logits(x_next[j, :self.n], None if keep is None else keep[j]) for j in rows])
        if carry is None:
            return logits
        return torch.where(keep, carry[1], logits)

    def parent_logits(self, nodes: Sequence[torch.Tensor]) -> torch.Tensor:
        """States [(1, K, D)] -> their (N, A) atom logits (:meth:`node_logits`), read once per batch by
        :meth:`node_truth`, :meth:`reachable` and :meth:`carry`."""
        return torch.cat([self.node_logits(x) for x in nodes])

    def node_truth(self, parents: torch.Tensor) -> np.ndarray | None:
        """Nodes' logits (N, A) (:meth:`parent_logits`) -> their decoded truth (N, A) when
        preconditions or frame axioms read it."""
        if self.preconditions is None and self.frame is None:
            return None
        return self.decode_logits(parents)[0]

    def kept(self, truth: np.ndarray | None, node_of: torch.Tensor, groups: torch.Tensor) -> torch.Tensor | None:
        """Rows (P,) of nodes with decoded ``truth`` (:meth:`node_truth`; their node index ``node_of``,
        their (skill, target) ``groups``) -> (P, A) bool: the atoms each row copies from its node --
        those its (skill, target) may not change (:meth:`require_effects`) and its bystanders
        (:meth:`require_frame`); None when nothing is copied."""
        keep = None if self.effects is None else ~self.effects[groups]
        if self.frame is not None:
            args, hold = self.frame
            held = torch.from_numpy(held_names(truth, self.n))[node_of]
            rows = torch.arange(len(groups))
            target_free = ~held[rows, groups % self.n]                              # (P,) target not held
            held[rows, groups % self.n] = True                                      # (P, n) names touched
            bystander = hold[groups // self.n] & ~((held.float() @ args.T) > 0)    # (P, A)
            keep = bystander if keep is None else keep | bystander
            if self.frame_own is not None:
                keep = keep | (self.frame_own[groups] & target_free[:, None])
            if self.frame_pairs is not None:
                keep = keep | self._pairs_kept(truth, node_of, groups, args, target_free)
            if self.frame_held is not None:
                keep = keep | self._held_kept(truth, node_of, groups, target_free)
        return keep

    def _pairs_kept(self, truth: np.ndarray, node_of: torch.Tensor, groups: torch.Tensor, args: torch.Tensor,
                    target_free: torch.Tensor) -> torch.Tensor:
        """(P, A) bool: the relations of each row's target (not held at its node) with a name not
        carried there that the target-pair frame keeps at their value in the node."""
        value = torch.from_numpy(truth)[node_of]                                    # (P, A) at the node
        carried = torch.from_numpy(carried_names(truth, self.n))[node_of].float()  # (P, n)
        free = ~((carried @ args.T) > 0)                                            # no name carried
        kept = torch.where(value, self.frame_pairs[1][groups], self.frame_pairs[0][groups])
        return kept & free & target_free[:, None]

    def _held_kept(self, truth: np.ndarray, node_of: torch.Tensor, groups: torch.Tensor,
                   target_free: torch.Tensor) -> torch.Tensor:
        """(P, A) bool: the relations between a name held at each row's node and a name apart from the
        row's target there (:func:`~.frame.node_apart`) that the held-pair frame keeps at their value."""
        value = torch.from_numpy(truth)[node_of]                                    # (P, A) at the node
        held = torch.from_numpy(held_names(truth, self.n))[node_of]                 # (P, n)
        apart = torch.from_numpy(node_apart(truth, self.n))[node_of, groups % self.n]   # (P, n)
        first, second = (torch.from_numpy(np.maximum(v, 0)) for v in atom_pairs(self.n))
        skill, tab = groups // self.n, self.frame_held                              # (2 values, 2 sides, S, A)
        out = torch.zeros_like(value)
        for side, (h, x) in enumerate(((first, second), (second, first))):          # (held, x), (x, held)
            kept = torch.where(value, tab[1, side][skill], tab[0, side][skill])
            out |= kept & held[:, h] & apart[:, x]
        return out & target_free[:, None]

    def carry(self, parents: torch.Tensor, truth: np.ndarray | None, node_of: torch.Tensor,
              groups: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor] | None:
        """The (P,) rows of nodes with logits ``parents`` (N, A) -> (keep (P, A) bool, parent logits
        (P, A)): what each row copies from its node (:meth:`kept`); None when nothing is copied."""
        keep = self.kept(truth, node_of, groups)
        if keep is None:
            return None
        return keep, parents[node_of]

    def reachable(self, parents: torch.Tensor, truth: np.ndarray | None, pairs: list[list[tuple[int, int]]],
                  goal: GoalMask, left: int = 1) -> list[list[tuple[int, int]]]:
        """Nodes' logits (N, A) and decoded truth, and per node its (skill, target) pairs
        (:meth:`_pairs`) -> those whose candidates may still satisfy ``goal`` within ``left`` steps
        (this one included).

        ``left`` = 1: not a pair that copies from its node (:meth:`kept`) the atom of a positive goal
        literal whose logit there is <= 0 -- its every candidate keeps that atom false (decoding,
        invariants included, never makes an atom with a logit <= 0 true). ``left`` > 1 (frame axioms
        only): of those atoms, the ones that every skill keeps while none of their names is touched,
        and none of whose names may be held at the node (InHand logit > 0), can be changed by a later
        step only by targeting one of their names (plan/reach.py; atoms of the pair's own target are
        left out too): a pair is skipped when ``left`` - 1 names cannot cover them, and with ``left`` = 2
        and the invariants (one held name at most) also when no single step after it could change
        every goal atom it keeps false (:func:`~.reach.finishable`). Negative literals are not used:
        the invariants may set a copied true atom false."""
        want = torch.from_numpy(goal.index[goal.value])
        flat = [(i, s * self.n + t) for i, p in enumerate(pairs) for s, t in p]
        if not flat or len(want) == 0 or (left > 1 and not self.frames_hands):
            return pairs
        node_of, groups = (torch.tensor(v) for v in zip(*flat))
        keep = self.kept(truth, node_of, groups)
        if keep is None:
            return pairs
        stuck = keep[:, want] & (parents[:, want] <= 0)[node_of]                  # (P, G) copied and false
        if left == 1:
            blocked = stuck.any(dim=1).numpy()
        else:
            args, hold = self.frame
            names = args[want] > 0                                              # (G, n)
            touched = (parents[:, held_names_index(self.n)] > 0)[node_of]        # (P, n) may be held
            touched[torch.arange(len(groups)), groups % self.n] = True          # or is the target
            blocked = np.zeros(len(groups), dtype=bool)
            if left == 2 and self.invariants is not None:                       # one held name at most
                sure = (keep & (parents <= 0)[node_of]).numpy()                 # (P, A) false after the step
                blocked = ~finishable(stuck.numpy(), sure, touched.numpy(), want.numpy(), self.last_step())
            stuck &= hold.all(dim=0)[want] & ~((touched.float() @ names.float().T) > 0)
            blocked |= ~coverable(stuck.numpy(), names.numpy(), left - 1)
        out: list[list[tuple[int, int]]] = [[] for _ in pairs]
        for (i, g), b in zip(flat, blocked.tolist()):
            if not b:
                out[i].append(divmod(g, self.n))
        return out

    def last_step(self) -> LastStep:
        """The rules of :meth:`kept` as tables over this sampler's (skill, target) pairs (plan/reach.py);
        built on first use after the last ``require_*`` call."""
        if self._last is None:
            self._last = self._build_last_step()
        return self._last

    def _build_last_step(self) -> LastStep:
        S, n = len(self.skills), self.n
        args, hold = self.frame
        A = args.shape[0]
        allowed = np.ones((S * n, 3), dtype=bool)
        if self.preconditions is not None:
            pre, fixture = self.preconditions
            rows = [SKILLS.index(k) for k in self.skills]
            possible = pre.possible()[rows]                                           # (S, 3 cells, 2 kinds)
            allowed = possible[:, :, fixture.astype(int)].transpose(0, 2, 1).reshape(S * n, 3)
        none = np.zeros((S * n, A), dtype=bool)
        first, second = atom_pairs(n)
        return LastStep(allowed, none if self.effects is None else ~self.effects.numpy(), hold.numpy(),
                        none if self.frame_own is None else self.frame_own.numpy(),
                        none if self.frame_pairs is None else self.frame_pairs[0].numpy(),
                        args.numpy() > 0, first, second)

    @property
    def frames_hands(self) -> bool:
        """Do the frame axioms keep, for every skill, ``InHand`` of the names a step does not touch
        (so that only a target starts being held; :meth:`reachable` with ``left`` > 1 needs it)?"""
        if self.frame is None:
            return False
        return bool(self.frame[1][:, held_names_index(self.n)].all())

    def decode(self, x: torch.Tensor) -> tuple[np.ndarray, np.ndarray]:
        """x (1, K, D), a node's state -> truth (1, A) and confidence (1,) (see :meth:`decode_logits`)."""
        return self.decode_logits(self.node_logits(x))

    def decode_logits(self, logits: torch.Tensor) -> tuple[np.ndarray, np.ndarray]:
        """(P, A) logits -> truth (P, A) and confidence (P,) (projected, see :meth:`require`)."""
        truth, conf = truth_and_confidence(logits)
        if self.invariants is None:
            return truth, conf
        fixed, conf = self.invariants.project(logits.numpy())
        self.repaired += int((fixed != truth).any(axis=1).sum())
        return fixed, conf

    def require_preconditions(self, preconditions: Preconditions, fixture: np.ndarray) -> None:
        """Evaluate only the (skill, target) pairs that ``preconditions`` allow in each node;
        ``fixture`` (n,) bool says which names are fixtures."""
        self._last = None
        self.preconditions = (preconditions, np.asarray(fixture, dtype=bool))

    def _pairs(self, nodes: Sequence[torch.Tensor], truth: np.ndarray | None) -> list[list[tuple[int, int]]]:
        """States [(1, K, D)] and their truth (:meth:`node_truth`) -> per node the (skill, target)
        pairs to evaluate, skill-major."""
        S, n = len(self.skills), self.n
        if self.preconditions is None:
            return [[(s, t) for s in range(S) for t in range(n)] for _ in nodes]
        held = held_names(truth, n)                                             # (N, n)
        pre, fixture = self.preconditions
        rows = [SKILLS.index(k) for k in self.skills]
        out = []
        for h in held:
            ok = pre.allowed(h, fixture).reshape(len(SKILLS), n)                # rows in SKILLS order
            out.append([(s, t) for s in range(S) for t in range(n) if ok[rows[s], t]])
        return out

    def expand(self, x: torch.Tensor) -> list[Candidate]:
        """x (1, K, D) -> its candidates (see :meth:`expand_many`)."""
        return self.expand_many([x])[0]

    def hold_static(self, columns: torch.Tensor, root_logits: torch.Tensor) -> None:
        """Decode the atoms ``columns`` (A,) bool as ``root_logits`` (A,) in every predicted state.

        The symbol heads then run only where an atom is free: the unary heads on the names with a
        free unary atom (not the fixtures), the binary heads on the ordered pairs with a free atom
        (not the diagonal, not two fixtures; e.g. 30 of Rearrangement's 7 x 7 pairs): most of a
        node's decoding cost."""
        self.static = (columns, root_logits)
        n, U, nb = self.n, len(UNARY), len(BINARY)
        nu = n * U
        slots = [i for i in range(n) if not bool(columns[i * U:(i + 1) * U].all())]
        pairs = [(i, j) for i in range(n) for j in range(n) if i != j]           # flatten()'s binary order
        free = [q for q in range(len(pairs)) if not bool(columns[nu + q * nb:nu + (q + 1) * nb].all())]
        self._free = (torch.tensor(slots, dtype=torch.long),
                      torch.tensor([i * U + u for i in slots for u in range(U)], dtype=torch.long),
                      torch.tensor([pairs[q][0] for q in free], dtype=torch.long),
                      torch.tensor([pairs[q][1] for q in free], dtype=torch.long),
                      torch.tensor([nu + q * nb + p for q in free for p in range(nb)], dtype=torch.long))

    def logits(self, x_next: torch.Tensor, keep: torch.Tensor | None = None) -> torch.Tensor:
        """x_next (P, n, D) -> (P, A) atom logits, the static atoms held (see :meth:`hold_static`).

        With ``keep`` (P, A) bool -- atoms the caller overwrites (:meth:`next_logits`) -- a slot all of
        whose unary atoms, or a binary pair all of whose atoms, are kept in a row is not computed there
        (its logits are left 0)."""
        if self.static is None:
            return flatten(*self.model.decode_symbols(x_next), self.n)
        cols, root = self.static
        slots, unary_cols, left, right, binary_cols = self._free
        P, heads = len(x_next), self.model.rep.symbols
        if keep is None:
            unary, binary = heads.at(x_next, slots, left, right)               # (P, T, U), (P, Q, Bn)
        else:
            need = ~keep[:, unary_cols].reshape(P, len(slots), -1).all(dim=2)  # (P, T) slots to compute
            r, t = torch.nonzero(need, as_tuple=True)
            unary = x_next.new_zeros(P, len(slots), len(UNARY))
            unary[r, t] = heads.unary_rows(x_next, r, slots[t])
            need = ~keep[:, binary_cols].reshape(P, len(left), -1).all(dim=2)  # (P, Q) pairs to compute
            r, q = torch.nonzero(need, as_tuple=True)
            binary = unary.new_zeros(P, len(left), len(BINARY))
            binary[r, q] = heads.pairs_at(x_next, r, left[q], right[q])
        logits = root.to(unary.dtype).expand(P, -1).clone()
        logits[:, unary_cols] = unary.reshape(P, -1)
        logits[:, binary_cols] = binary.reshape(P, -1)
        logits[:, cols] = root[cols]
        return logits

    def _finish(self, x_next: torch.Tensor, groups: np.ndarray, params: np.ndarray, extra_score: np.ndarray | None,
                pixels: np.ndarray, carry: tuple[torch.Tensor, torch.Tensor] | None, node_of: np.ndarray,
                n_nodes: int, points: np.ndarray | None = None) -> list[list[Candidate]]:
        """The (P,) rows of a batch of ``n_nodes`` nodes -> each node's candidates. ``params`` (P, k):
        each row's skill parameter (a candidate's ``param`` is its row as a tuple); ``points`` (P, 3)
        their world points (the ``region`` pixel choice; without them it is ``central``). ``carry`` says
        what each row copies from its node (:meth:`carry`), ``node_of`` (P,) its node's index, sorted
        (a node's rows are contiguous)."""
        logits = self.next_logits(x_next, carry)
        truth, conf = self.decode_logits(logits)
        score = conf * extra_score if extra_score is not None else conf
        keys = state_keys(truth)
        if self.record_maps and self.maps is None:
            first = node_of == node_of[0]
            self.maps = {"groups": groups[first], "pixels": pixels[first], "keys": keys[:int(first.sum())],
                         "confidence": score[first], "skills": self.skills, "n": self.n}
        starts = np.flatnonzero(np.r_[True, node_of[1:] != node_of[:-1]])
        ends = np.r_[starts[1:], len(node_of)]
        out: dict[int, list[Candidate]] = {}
        for a, b in zip(starts.tolist(), ends.tolist()):
            if self.cfg.pixelwise:
                rows = range(a, b)
            elif self.cfg.pixel_choice == "region" and points is not None:
                rows = [a + i for i in region_central_per_key(groups[a:b], self._goal_keys(truth[a:b], keys[a:b]),
                                                              pixels[a:b], points[a:b], score[a:b],
                                                              cache=self.patches)]
            elif self.cfg.pixel_choice in ("central", "region"):
                rows = [a + i for i in central_per_key(groups[a:b], self._goal_keys(truth[a:b], keys[a:b]),
                                                       pixels[a:b])]
            else:
                rows = [a + i for i in best_per_key(groups[a:b], keys[a:b], score[a:b])]
            out[int(node_of[a])] = [self._candidate(x_next, logits, groups, params, keys, truth, score, conf,
                                                    pixels, i) for i in rows]
        return [out.get(k, []) for k in range(n_nodes)]

    def _goal_keys(self, truth: np.ndarray, keys: list[bytes]) -> list[bytes]:
        """Rows' truth (P, A) and state keys -> the keys to group them by for the pixel choice: one
        shared key (empty, unlike any state's) for the rows satisfying :meth:`require_goal`'s goal."""
        if self.goal is None:
            return keys
        reach = np.all(truth[:, self.goal.index] == self.goal.value, axis=1)
        return [b"" if r else k for k, r in zip(keys, reach.tolist())]

    def _candidate(self, x_next, logits, groups, params, keys, truth, score, conf, pixels, i: int) -> Candidate:
        """Row i of a batch as a candidate (its state and, with effects or frame axioms, its logits kept)."""
        s, t = divmod(int(groups[i]), self.n)
        state = x_next[i:i + 1]
        if self.keeps_logits:                            # the state is held too, so its id stays its own
            self.kept_logits[id(state)] = (state, logits[i:i + 1])
        return Candidate(self.skills[s], t, tuple(params[i].tolist()), state, keys[i], truth[i], float(score[i]),
                         {"pixel": [int(v) for v in pixels[i]], "state_confidence": float(conf[i])})

    def _count(self, rows: int) -> None:
        self.evaluations += rows
        self.forward_passes += -(-rows // self.cfg.chunk)


def observed_cell_levels(mask: np.ndarray, map_size: int) -> list[torch.Tensor]:
    """An observed (H, W) bool mask -> the flat indices of the ``map_size`` map cells wholly inside it,
    at least half inside it, and touching it: each level a superset of the one before; only the
    non-empty levels (none: invisible)."""
    s = mask.shape[0] // map_size
    cover = mask[: s * map_size, : s * map_size].reshape(map_size, s, map_size, s).mean(axis=(1, 3))
    levels = [np.flatnonzero(cover >= need) for need in (1.0, 0.5, 1e-9)]
    return [torch.from_numpy(idx) for idx in levels if len(idx)]


def observed_cells(mask: np.ndarray, map_size: int) -> torch.Tensor | None:
    """An observed (H, W) bool mask -> the flat indices of the ``map_size`` map cells to try: those
    wholly inside the mask, else those at least half inside, else any it touches (None: invisible)."""
    levels = observed_cell_levels(mask, map_size)
    return levels[0] if levels else None


def _centre(cells: torch.Tensor, map_size: int) -> np.ndarray:
    """Flat map cells (P,) -> their mean (row, col)."""
    c = cells.numpy()
    return np.array([(c // map_size).mean(), (c % map_size).mean()])


class GroundedSampler(_Base):
    """Ours: candidate pixels from the predicted mask over the skill-effect map (module docstring)."""

    def __init__(self, model, n_names: int, skills: Sequence[str], cfg: SamplerConfig):
        super().__init__(model, n_names, skills, cfg)
        self.root: torch.Tensor | None = None
        self.seen_cells: list[torch.Tensor | None] = [None] * n_names
        self.seen_levels: list[list[torch.Tensor]] = [[] for _ in range(n_names)]
        self.seen_centre: list[np.ndarray | None] = [None] * n_names
        self.fixed = np.zeros(n_names, dtype=bool)

    def observe(self, root: torch.Tensor, frame, names: Sequence[str], n_roles: int | None) -> None:
        """Use ``frame``'s masks for the state ``root`` (the object expanded first), for the fixtures
        (names after the first ``n_roles``) at every node, and for an object at any node whose
        predicted mask is centred within ``SamplerConfig.snap`` cells of its observed one.

        A model without f_seg (Ours w.o. seg) is left as it is: the observed masks stand in for
        f_seg's predictions, and giving them to a model that has none would hand it the segmentation
        the ablation takes away (its candidates stay the whole map, as in the paper). With them Ours
        w.o. seg succeeded in 29 of 40 Rearrangement episodes, more than Ours, without them in none
        (RESULTS.extra.md, thirty-sixth session)."""
        if self.model.rep.seg is None:
            return
        self.root = root
        self.seen_levels = [observed_cell_levels(frame.masks[nm] & (frame.depth > 0), self.model.cfg.map_size)
                            for nm in names[: self.n]]
        self.seen_cells = [levels[0] if levels else None for levels in self.seen_levels]
        self.seen_centre = [None if c is None else _centre(c, self.model.cfg.map_size) for c in self.seen_cells]
        self.fixed = np.arange(self.n) >= (self.n if n_roles is None else n_roles)

    def _unmoved(self, t: int, idx: torch.Tensor) -> bool:
        """Is the predicted mask (cells ``idx``) of name t centred within ``snap`` cells of its observed
        mask? (Never without f_seg: its "mask" is the whole map.)"""
        c = self.seen_centre[t]
        return c is not None and len(idx) > 0 and self.model.rep.seg is not None and \
            float(np.hypot(*(_centre(idx, self.model.cfg.map_size) - c))) <= self.cfg.snap

    def _cells(self, targets: Sequence[int], prob: torch.Tensor, at_root: bool,
               held: np.ndarray | None = None) -> list[torch.Tensor]:
        """Target slots (T,), the node's mask probabilities (n, h*w) (rows of the targets, and with
        ``SamplerConfig.occlusion`` of every object; others zero) and the names it holds (n,) -> per
        target the flat cell indices to evaluate."""
        out, covered = [], None
        for t in targets:
            p = prob[t]
            idx = self.seen_cells[t] if at_root or self.fixed[t] else None
            if idx is None:
                idx = torch.nonzero(p > self.cfg.threshold, as_tuple=True)[0]
                if self.seen_cells[t] is not None and self._unmoved(t, idx):
                    idx = self.seen_cells[t]
                    if self.cfg.occlusion:
                        covered = self._moved_cover(prob, held) if covered is None else covered
                        idx = idx if covered[idx].all() else idx[~covered[idx]]
            if len(idx) == 0:
                idx = p.argmax().reshape(1)
            if not self.cfg.pixelwise and len(idx) > self.cfg.max_pixels:
                idx = idx[torch.linspace(0, len(idx) - 1, self.cfg.max_pixels).round().long()]
            out.append(idx)
        return out

    def _moved_cover(self, prob: torch.Tensor, held: np.ndarray | None) -> torch.Tensor:
        """(h*w,) bool: the cells where the predicted mask (n, h*w) of an object the node has moved
        and does not hold (``held`` (n,) bool) passes the threshold (``SamplerConfig.occlusion``: an
        unmoved target's observed cells there are under it; when all of them are, all are kept)."""
        covered = torch.zeros(prob.shape[1], dtype=torch.bool)
        for u in range(self.n):
            if self.fixed[u] or self.seen_cells[u] is None or (held is not None and held[u]):
                continue
            on = prob[u] > self.cfg.threshold
            if on.any() and not self._unmoved(u, torch.nonzero(on, as_tuple=True)[0]):
                covered |= on
        return covered

    def _mask_names(self, nodes: Sequence[torch.Tensor], targets: list[list[int]]) -> list[list[int]]:
        """Per node the names f_seg runs on: its targets, and with ``SamplerConfig.occlusion`` every
        object below the root too (their masks may cover an unmoved target, :meth:`_moved_cover`)."""
        if not self.cfg.occlusion:
            return targets
        objects = set(np.flatnonzero(~self.fixed).tolist())
        return [sorted(set(ts) | objects) if ts and x is not self.root else ts for x, ts in zip(nodes, targets)]

    @torch.no_grad()
    def expand_many(self, nodes: Sequence[torch.Tensor], toward: GoalMask | None = None,
                    left: int = 1) -> list[list[Candidate]]:
        """States [(1, K, D)] -> each one's candidates (state (1, n, D), param = pixel (row, col) of
        the 128 frame), the rows of all the nodes in one batch: one f_seg pass over their targets, one
        f_aff pass over their (skill, target) pairs (its last convolution at the chosen cells only),
        f_trans and the decoding in chunks of ``chunk`` rows. f_seg runs on the targets of the pairs
        that are evaluated only (see :meth:`require_preconditions`; with ``toward``, only the pairs
        that may reach that goal in ``left`` steps, :meth:`reachable`).

        Only the task's n slots are carried: f_trans masks padded slots as keys and zeroes their
        outputs, so dropping them changes no valid slot's prediction and saves (K - n) tokens."""
        m, n = self.model, self.n
        parents = self.parent_logits(nodes)
        truth = self.node_truth(parents)
        pairs = self._pairs(nodes, truth)
        if toward is not None:
            pairs = self.reachable(parents, truth, pairs, toward, left)
        if not any(pairs):
            return [[] for _ in nodes]
        X = torch.cat([x[:, :n] for x in nodes])                                # (N, n, D)
        targets = [sorted({t for _, t in p}) for p in pairs]                    # per node, f_seg's targets
        prob = self._target_masks(X, self._mask_names(nodes, targets))          # (N, n, h*w)
        held = held_names(truth if truth is not None else self.decode_logits(parents)[0], n) \
            if self.cfg.occlusion else None
        pn, ps, pt, cells = self._pair_cells(nodes, pairs, targets, prob, held)
        row = torch.repeat_interleave(torch.arange(len(cells)), torch.tensor([len(c) for c in cells]))  # (P,) pair
        c = torch.cat(cells)                                                    # (P,) map cell
        node_of, tgt = pn[row], pt[row]
        g = ps[row] * n + tgt
        hidden = m.aff.hidden(ps, X[pn, pt])                                    # (pairs, c, h, w)
        feats = m.aff.at(hidden, row, c) * prob[node_of, tgt, c].unsqueeze(-1)  # (P, d), masked by f_seg
        x_next = torch.cat([m.trans(X[node_of[j]], tgt[j], m.effect_in(feats[j]), infer_valid(X[node_of[j]]))
                            for j in torch.arange(len(g)).split(self.cfg.chunk)])
        self._count(len(g))
        pixels = map_to_pixel(c, m.cfg.map_size).numpy()
        return self._finish(x_next, g.numpy(), pixels, None, pixels,
                            self.carry(parents, truth, node_of, g), node_of.numpy(), len(nodes), self.points_at(pixels))

    def _target_masks(self, X: torch.Tensor, targets: list[list[int]]) -> torch.Tensor:
        """X (N, n, D) and each node's target slots -> f_seg's probabilities (N, n, h*w) on those
        targets (zero elsewhere: never read)."""
        tn = torch.tensor([i for i, ts in enumerate(targets) for _ in ts])
        tt = torch.tensor([t for ts in targets for t in ts])
        prob = X.new_zeros(*X.shape[:2], self.model.cfg.map_size ** 2)
        prob[tn, tt] = self.model.target_mask(X[tn, tt]).flatten(1)
        return prob

    def _pair_cells(self, nodes: Sequence[torch.Tensor], pairs: list[list[tuple[int, int]]],
                    targets: list[list[int]], prob: torch.Tensor, held: np.ndarray | None = None
                    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, list[torch.Tensor]]:
        """Every (node, skill, target) to evaluate -> its node (Q,), skill (Q,), target (Q,) and cells
        (``held`` (N, n): the names each node holds, for :meth:`_moved_cover`)."""
        rows: list[tuple[int, int, int, torch.Tensor]] = []
        for i, (x, ts) in enumerate(zip(nodes, targets)):
            cells = dict(zip(ts, self._cells(ts, prob[i], x is self.root, None if held is None else held[i])))
            rows += [(i, s, t, self._allowed_cells(s, t, cells[t], x)) for s, t in pairs[i]]
        pn, ps, pt = (torch.tensor([r[k] for r in rows]) for k in range(3))
        return pn, ps, pt, [r[3] for r in rows]

    def _allowed_cells(self, s: int, t: int, cells: torch.Tensor, node: torch.Tensor) -> torch.Tensor:
        """Flat map cells (P,) of (skill s, target t) at ``node`` less those :meth:`_Base.allowed` leaves
        out; when that leaves none, the cells at least half inside the target's observed mask, then
        those touching it, less those left out (a small object has few cells wholly inside its mask,
        all near the one that failed); when every level would go, all of ``cells`` stay."""
        if node is not self.avoid_node or (s, t) not in self.avoided:
            return cells
        for level in [cells] + self.seen_levels[t][1:]:
            keep = far_from(map_to_pixel(level, self.model.cfg.map_size).numpy(), self.avoided[(s, t)],
                            self.avoid_radius)
            if keep.any():
                return level[torch.from_numpy(keep)]
        return cells


class DAFSampler(_Base):
    """DAF: sampled 3D points per target, scored with the feasibility head (module docstring)."""

    def __init__(self, model, n_names: int, skills: Sequence[str], cfg: SamplerConfig, frame, names: Sequence[str],
                 seed: int = 0):
        super().__init__(model, n_names, skills, cfg)
        rng = np.random.default_rng(seed)
        self.points, self.pixels = [], []
        for name in names:
            rc = np.argwhere(frame.masks[name] & (frame.depth > 0))
            if len(rc) > cfg.max_pixels and not cfg.pixelwise:
                rc = rc[np.sort(rng.choice(len(rc), cfg.max_pixels, replace=False))]
            self.pixels.append(rc)
            self.points.append(backproject(rc, frame.depth[rc[:, 0], rc[:, 1]], frame.K, frame.extrinsic)
                               if len(rc) else np.zeros((0, 3)))

    @torch.no_grad()
    def expand_many(self, nodes: Sequence[torch.Tensor], toward: GoalMask | None = None,
                    left: int = 1) -> list[list[Candidate]]:
        """States [(1, K, D)] -> each one's candidates (param = 3D point (x, y, z) in metres; with
        ``toward`` only of the pairs that may reach that goal in ``left`` steps, :meth:`_Base.reachable`)."""
        parents = self.parent_logits(nodes)
        truth = self.node_truth(parents)
        pairs = self._pairs(nodes, truth)
        if toward is not None:
            pairs = self.reachable(parents, truth, pairs, toward, left)
        return [self._expand(x, p, parents[i:i + 1], None if truth is None else truth[i:i + 1])
                for i, (x, p) in enumerate(zip(nodes, pairs))]

    def _expand(self, x: torch.Tensor, pairs: list[tuple[int, int]], parent: torch.Tensor,
                truth: np.ndarray | None) -> list[Candidate]:
        """One node x (1, K, D), its (skill, target) pairs, its logits (1, A) and its truth (1, A) ->
        its candidates."""
        n = self.n
        if not pairs:
            return []
        keep = [self.allowed(s, t, self.pixels[t], x) for s, t in pairs]
        g = np.concatenate([np.full(int(k.sum()), s * n + t) for (s, t), k in zip(pairs, keep)]).astype(int)
        pts = np.concatenate([self.points[t][k] for (_, t), k in zip(pairs, keep)]).astype(np.float32)
        pix = np.concatenate([self.pixels[t][k] for (_, t), k in zip(pairs, keep)]).reshape(-1, 2)
        if len(g) == 0:
            return []
        gt = torch.from_numpy(g)
        sk, tg, prm = gt // n, gt % n, torch.from_numpy(pts)
        outs, feas = [], []
        for j in torch.arange(len(g)).split(self.cfg.chunk):
            xs = x.expand(len(j), -1, -1)
            outs.append(self.model.transition(xs, sk[j], tg[j], prm[j]))
            feas.append(torch.sigmoid(self.model.feasibility(xs, sk[j], tg[j], prm[j])))
        self._count(len(g))
        carry = self.carry(parent, truth, torch.zeros(len(g), dtype=torch.long), gt)
        return self._finish(torch.cat(outs), g, pts, torch.cat(feas).numpy().astype(np.float64), pix,
                            carry, np.zeros(len(g), dtype=np.int64), 1, pts.astype(np.float64))[0]
