"""A live simulator :class:`~gentp_cli.sim.camera.Frame` -> the model's input batch.

The slots are the task's names (roles, then its fixtures) in that order, exactly as the
datasets store them (:func:`gentp_cli.data.snapshot.snapshot`), padded to the model's K; the
frame goes through the same :func:`gentp_cli.train.frames.frames_from_arrays` as training data.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import torch

from ..symbols import BINARY, UNARY
from ..train.frames import frames_from_arrays


def frame_batch(frame, names: Sequence[str], size: int, K: int, device="cpu") -> dict[str, torch.Tensor]:
    """frame (rgb (H,W,3), depth (H,W), masks name -> (H,W)) -> rgb (1,3,s,s), masks (1,K,s,s),
    depth (1,1,s,s), valid (1,K) (labels are zeros: the planner never reads them)."""
    n = len(names)
    masks = np.stack([frame.masks[nm] for nm in names])[None]                      # (1, n, H, W)
    fs = frames_from_arrays(frame.rgb[None], frame.depth[None].astype(np.float32), masks,
                            np.zeros((1, n, len(UNARY)), np.int8), np.zeros((1, n, n, len(BINARY)), np.int8),
                            size, K, "observation")
    return fs.batch(np.array([0]), device)
