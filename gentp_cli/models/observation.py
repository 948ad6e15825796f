"""Object-centric observations: a frame and its object masks -> per-object input images.

A batch is a dict of tensors (``B`` frames, ``K`` object slots, any square side ``S``):

* ``rgb``   (B, 3, S, S) float in [0, 1]
* ``masks`` (B, K, S, S) float in [0, 1] (a slot's mask; soft after downsampling)
* ``valid`` (B, K) bool (slot holds an object or fixture; padding is False)
* ``depth`` (B, 1, S, S) float metres (only read when the model uses depth)

Every named body is a slot: the task's objects first, then the five fixtures (counter, sink,
stove, microwave, table), as the dataset orders them. Fixtures are objects to the model: they
have masks and predicate labels (e.g. ``Inside(towel, sink)``), and the planner may target them.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

DEPTH_NORM = 2.0  # metres; depth is divided by this before entering the encoder


def resize(img: torch.Tensor, size: int) -> torch.Tensor:
    """(..., C, S, S) -> (..., C, size, size) by area averaging (identity when S == size)."""
    if img.shape[-1] == size and img.shape[-2] == size:
        return img
    lead = img.shape[:-3]
    flat = img.reshape(-1, *img.shape[-3:]).float()
    out = F.interpolate(flat, size=(size, size), mode="area" if img.shape[-1] > size else "bilinear",
                        **({} if img.shape[-1] > size else {"align_corners": False}))
    return out.reshape(*lead, img.shape[-3], size, size)


def object_inputs(batch: dict[str, torch.Tensor], size: int, use_depth: bool) -> torch.Tensor:
    """Per-object input images (B, K, C, size, size); C = 6 (masked RGB + RGB), or 8 with depth."""
    rgb = resize(batch["rgb"], size)                       # (B, 3, s, s)
    masks = resize(batch["masks"], size)                   # (B, K, s, s)
    K = masks.shape[1]
    whole = rgb.unsqueeze(1).expand(-1, K, -1, -1, -1)     # (B, K, 3, s, s)
    parts = [whole * masks.unsqueeze(2), whole]
    if use_depth:
        depth = resize(batch["depth"], size).unsqueeze(1).expand(-1, K, -1, -1, -1) / DEPTH_NORM
        parts += [depth * masks.unsqueeze(2), depth]
    return torch.cat(parts, dim=2)


def mask_colour(batch: dict[str, torch.Tensor], size: int) -> torch.Tensor:
    """(B, K, 4): each slot's mean RGB inside its mask (0 for an empty mask) and the square root of
    the share of the ``size`` x ``size`` image its mask covers."""
    return colour_stats(resize(batch["rgb"], size), resize(batch["masks"], size))


def colour_stats(rgb: torch.Tensor, masks: torch.Tensor) -> torch.Tensor:
    """rgb (B, 3, S, S) in [0, 1] and masks (B, K, S, S) in [0, 1] -> (B, K, 4): the mean RGB inside
    each mask (0 for an empty one) and the square root of the share of the image it covers."""
    area = masks.sum(dim=(2, 3))                           # (B, K)
    colour = torch.einsum("bkhw,bchw->bkc", masks, rgb) / area.clamp(min=1e-6).unsqueeze(-1)
    return torch.cat([colour, (area / (masks.shape[-1] * masks.shape[-2])).sqrt().unsqueeze(-1)], dim=-1)


def full_res_colour(rgb: torch.Tensor, masks: torch.Tensor) -> torch.Tensor:
    """rgb (F, H, W, 3) uint8 and hard masks (F, N, H, W) bool of the camera frame -> (F, N, 4):
    :func:`mask_colour`'s statistics before any downsampling (an object of a few dozen pixels
    keeps its own colour instead of mixing with its neighbours at the model's input side)."""
    return colour_stats(rgb.permute(0, 3, 1, 2).float() / 255.0, masks.float())


def pixel_to_map(pixel: torch.Tensor, map_size: int, frame_size: int = 128) -> torch.Tensor:
    """(B, 2) (row, col) pixels of the ``frame_size`` camera frame -> (B,) flat indices of a
    ``map_size`` x ``map_size`` map (nearest cell)."""
    rc = (pixel.float() + 0.5) * (map_size / frame_size)
    rc = rc.long().clamp(0, map_size - 1)
    return rc[:, 0] * map_size + rc[:, 1]


def map_to_pixel(index: torch.Tensor, map_size: int, frame_size: int = 128) -> torch.Tensor:
    """(P,) flat map indices -> (P, 2) (row, col) pixels of the frame at the cells' centres."""
    scale = frame_size / map_size
    rows, cols = index // map_size, index % map_size
    return torch.stack([((rows.float() + 0.5) * scale).long(), ((cols.float() + 0.5) * scale).long()], dim=1)
