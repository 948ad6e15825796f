"""Datasets as model-ready tensors: frames (pretraining) and trajectories (exploration).

Frames are downsampled once, on load, to the model's input side ``s`` (area averaging) and
padded to ``K`` slots: ``rgb`` (F, 3, s, s) uint8, ``masks`` (F, K, s, s) uint8 (soft mask x 255),
``depth`` (F, 1, s, s) float16 metres, ``valid`` (F, K) bool, ``unary`` (F, K, U) int8 and
``binary`` (F, K, K, Bn) int8 (-1: no label), and ``colour`` (F, K, 4) float32, each slot's mean
colour and mask size at the camera's full resolution (:func:`~..models.observation.full_res_colour`).
:meth:`FrameSet.batch` gives the dict the models read.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
import torch

from ..data.reader import Dataset, open_dataset
from ..data.schema import DEPTH_SCALE, SKILLS
from ..errors import UserError
from ..models.observation import full_res_colour, resize
from ..symbols import BINARY, UNARY


@dataclass
class FrameSet:
    """Model-ready frames (see the module docstring for the shapes)."""

    rgb: torch.Tensor
    masks: torch.Tensor
    depth: torch.Tensor
    valid: torch.Tensor
    unary: torch.Tensor
    binary: torch.Tensor
    colour: torch.Tensor

    def __len__(self) -> int:
        return len(self.rgb)

    def batch(self, idx: torch.Tensor | np.ndarray, device: torch.device | str = "cpu") -> dict[str, torch.Tensor]:
        """Frames ``idx`` -> rgb/masks float in [0, 1], depth, valid, unary, binary on ``device``."""
        idx = torch.as_tensor(idx, dtype=torch.long)
        return {"rgb": self.rgb[idx].to(device).float() / 255.0, "masks": self.masks[idx].to(device).float() / 255.0,
                "depth": self.depth[idx].to(device).float(), "valid": self.valid[idx].to(device),
                "unary": self.unary[idx].to(device), "binary": self.binary[idx].to(device),
                "colour": self.colour[idx].to(device)}

    @staticmethod
    def cat(parts: list["FrameSet"]) -> "FrameSet":
        return FrameSet(*(torch.cat([getattr(p, f.name) for p in parts]) for f in fields(FrameSet)))

    def head(self, n: int) -> "FrameSet":
        """The first ``n`` frames."""
        return FrameSet(*(getattr(self, f.name)[:n] for f in fields(self)))


def frames_from_arrays(rgb: np.ndarray, depth: np.ndarray, masks: np.ndarray, unary: np.ndarray,
                       binary: np.ndarray, size: int, K: int, where: str = "data") -> FrameSet:
    """Full-resolution arrays rgb (F,H,W,3) uint8, depth (F,H,W) m, masks (F,N,H,W) bool, unary
    (F,N,U), binary (F,N,N,Bn) (-1 = no slot) -> a FrameSet at side ``size`` with K slots."""
    F_, N = masks.shape[:2]
    if unary.shape[-1] != len(UNARY) or binary.shape[-1] != len(BINARY):
        raise UserError(f"{where} has {unary.shape[-1]} unary / {binary.shape[-1]} binary predicates; this gentp "
                        f"expects {', '.join(UNARY)} / {', '.join(BINARY)}")
    if N > K:
        raise UserError(f"{where} has {N} object slots; the model has --max-objects {K}: raise it to at least {N}")
    pad = K - N
    out_masks = torch.zeros(F_, K, size, size, dtype=torch.uint8)
    m = resize(torch.from_numpy(masks.astype(np.float32)), size)
    out_masks[:, :N] = (m * 255).round().to(torch.uint8)
    rgb_t = resize(torch.from_numpy(np.ascontiguousarray(rgb)).permute(0, 3, 1, 2).float(), size)
    depth_t = resize(torch.from_numpy(depth.astype(np.float32))[:, None], size).half()
    un = np.pad(unary, ((0, 0), (0, pad), (0, 0)), constant_values=-1).astype(np.int8)
    bi = np.pad(binary, ((0, 0), (0, pad), (0, pad), (0, 0)), constant_values=-1).astype(np.int8)
    valid = torch.from_numpy(un[..., 0] >= 0)
    colour = torch.zeros(F_, K, 4)
    colour[:, :N] = full_res_colour(torch.from_numpy(np.ascontiguousarray(rgb)), torch.from_numpy(masks.astype(bool)))
    return FrameSet(rgb_t.round().clamp(0, 255).to(torch.uint8), out_masks, depth_t, valid,
                    torch.from_numpy(un), torch.from_numpy(bi), colour)


def open_checked(root: Path, kind: str) -> Dataset:
    """The dataset at ``root``; UserError when it is missing, damaged or of another kind."""
    return open_dataset(Path(root), kind)


def load_frames(ds: Dataset, splits: tuple[str, ...], size: int, K: int, max_frames: int = 0) -> FrameSet:
    """Every frame of the given splits of a pretraining dataset (the first ``max_frames`` if > 0)."""
    parts, total = [], 0
    for split in splits:
        for rec in ds.records(split):
            with ds.open(rec) as h5:
                a = {k: h5[k][()] for k in ("obs/rgb", "obs/depth", "obs/masks", "labels/unary", "labels/binary")}
            parts.append(frames_from_arrays(a["obs/rgb"], a["obs/depth"].astype(np.float32) / DEPTH_SCALE,
                                            a["obs/masks"], a["labels/unary"], a["labels/binary"], size, K,
                                            f"dataset {ds.root}"))
            total += len(parts[-1])
            if max_frames and total >= max_frames:
                return FrameSet.cat(parts).head(max_frames)
    if not parts:
        raise UserError(f"dataset {ds.root} has no frames in split(s) {', '.join(splits)}; "
                        f"its splits: {', '.join(ds.splits) or 'none'}")
    return FrameSet.cat(parts)


@dataclass
class TrajectorySet:
    """Exploration trajectories: all states in one FrameSet, actions per transition.

    ``state_start[i]`` is trajectory i's first state, ``action_start[i]`` its first action,
    ``length[i]`` its T; ``skill`` / ``target`` (A,) long, ``pixel`` (A, 2) long (row, col of the
    128x128 frame), ``point`` (A, 3) float, ``success`` (A,) bool."""

    states: FrameSet
    skill: torch.Tensor
    target: torch.Tensor
    pixel: torch.Tensor
    point: torch.Tensor
    success: torch.Tensor
    state_start: np.ndarray
    action_start: np.ndarray
    length: np.ndarray
    layouts: list[str]

    def __len__(self) -> int:
        return len(self.length)

    def windows(self, L: int, trajectories: np.ndarray | None = None) -> np.ndarray:
        """(W, 2) (trajectory, first step) of every window of L steps (shorter trajectories: one window)."""
        rows = [(i, t) for i in (range(len(self)) if trajectories is None else trajectories)
                for t in range(max(1, int(self.length[i]) - L + 1))]
        return np.asarray(rows, dtype=np.int64).reshape(-1, 2)

    def window_states(self, win: np.ndarray, L: int) -> np.ndarray:
        """Windows (W, 2) -> (W, L' + 1) state indices, L' = L clipped to the shortest trajectory."""
        L = min(L, int(self.length[win[:, 0]].min()))
        return (self.state_start[win[:, 0]] + win[:, 1])[:, None] + np.arange(L + 1)[None]

    def window_batch(self, win: np.ndarray, L: int, device) -> tuple[list[dict], dict[str, torch.Tensor]]:
        """Windows (W, 2) -> L + 1 frame batches (each of W frames) and the actions (W, L) per key."""
        states = self.window_states(win, L)                                    # (W, L' + 1)
        L = states.shape[1] - 1
        a0 = self.action_start[win[:, 0]] + win[:, 1]
        frames = [self.states.batch(states[:, t], device) for t in range(L + 1)]
        aidx = torch.as_tensor(a0[:, None] + np.arange(L)[None], dtype=torch.long)
        acts = {k: getattr(self, k)[aidx].to(device) for k in ("skill", "target", "pixel", "point", "success")}
        return frames, acts


@torch.no_grad()
def encode_states(encode, states: FrameSet, device, batch: int = 64) -> torch.Tensor:
    """Every state through a frozen encoder ``encode(batch) -> (B, K, D)``, once: (S, K, D) on ``device``.

    A frozen f_enc gives the same embedding of a frame in every epoch, so transition training on a
    pretrained representation reads these instead of re-encoding each window's frames."""
    return torch.cat([encode(states.batch(torch.arange(i, min(i + batch, len(states))), device))
                      for i in range(0, len(states), batch)])


def load_trajectories(ds: Dataset, size: int, K: int, per_layout: int = 0) -> TrajectorySet:
    """Every trajectory of an exploration dataset as a TrajectorySet."""
    parts, skill, target, pixel, point, success, lengths, layouts = [], [], [], [], [], [], [], []
    for tr in ds.trajectories(per_layout=per_layout or None):
        st = tr["states"]
        n, N = len(st[0]["names"]), max(len(s["names"]) for s in st)
        H = st[0]["rgb"].shape[0]
        masks = np.zeros((len(st), N, H, H), bool)
        unary = np.full((len(st), N, len(UNARY)), -1, np.int8)
        binary = np.full((len(st), N, N, len(BINARY)), -1, np.int8)
        for t, s in enumerate(st):
            m = len(s["names"])
            masks[t, :m], unary[t, :m], binary[t, :m, :m] = s["masks"], s["unary"], s["binary"]
        parts.append(frames_from_arrays(np.stack([s["rgb"] for s in st]), np.stack([s["depth"] for s in st]),
                                        masks, unary, binary, size, K, f"dataset {ds.root}"))
        names = st[0]["names"]
        skill += [SKILLS.index(s) for s in tr["skills"]]
        target += [names.index(t) for t in tr["targets"]]
        pixel.append(np.asarray(tr["pixels"]).reshape(-1, 2))
        point.append(np.asarray(tr["points"], np.float32).reshape(-1, 3))
        success.append(np.asarray(tr["success"]).astype(bool))
        lengths.append(len(tr["skills"]))
        layouts.append(tr["layout"])
        del n
    if not parts:
        raise UserError(f"dataset {ds.root} has no trajectories (per-layout {per_layout or 'all'})")
    length = np.asarray(lengths, np.int64)
    return TrajectorySet(FrameSet.cat(parts), torch.tensor(skill), torch.tensor(target),
                         torch.from_numpy(np.concatenate(pixel).astype(np.int64)),
                         torch.from_numpy(np.nan_to_num(np.concatenate(point))),
                         torch.from_numpy(np.concatenate(success)),
                         np.concatenate([[0], np.cumsum(length + 1)[:-1]]),
                         np.concatenate([[0], np.cumsum(length)[:-1]]), length, layouts)
