"""The one fixed camera: what a frame holds, and pixel <-> world conversions.

Pixels are (row, col) with row 0 at the top; the OpenCV pinhole convention is used with pixel
centres at +0.5. ``extrinsic`` maps world points to the camera frame (3 x 4, OpenCV axes).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import UserError


@dataclass
class Frame:
    """One rendered observation.

    rgb: (H, W, 3) uint8; depth: (H, W) float32 metres along the optical axis (0 = no surface);
    seg: (H, W) int32 actor ids; masks: name -> (H, W) bool for every role and fixture;
    K: (3, 3) intrinsics; extrinsic: (3, 4) world -> camera.
    """

    rgb: np.ndarray
    depth: np.ndarray
    seg: np.ndarray
    K: np.ndarray
    extrinsic: np.ndarray
    masks: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def shape(self) -> tuple[int, int]:
        return self.depth.shape

    def pixel_to_world(self, pixel: tuple[int, int]) -> np.ndarray:
        """The world point (3,) seen at ``pixel``; UserError when outside or on no surface."""
        check_pixel(pixel, self.shape)
        r, c = int(pixel[0]), int(pixel[1])
        d = float(self.depth[r, c])
        if not d > 0:
            raise UserError(f"pixel ({r}, {c}) sees no surface (depth 0); pick a pixel on an object or fixture")
        return backproject(np.array([[r, c]]), np.array([d]), self.K, self.extrinsic)[0]

    def name_at(self, pixel: tuple[int, int]) -> str | None:
        """Which role or fixture covers ``pixel`` (None for robot/background)."""
        r, c = int(pixel[0]), int(pixel[1])
        for name, m in self.masks.items():
            if m[r, c]:
                return name
        return None


def check_pixel(pixel: tuple[int, int], shape: tuple[int, int]) -> None:
    """UserError unless ``pixel`` = (row, col) lies inside an image of ``shape``."""
    h, w = shape
    try:
        r, c = int(pixel[0]), int(pixel[1])
    except (TypeError, ValueError, IndexError):
        raise UserError(f"pixel {pixel!r} is not a (row, col) pair of integers") from None
    if not (0 <= r < h and 0 <= c < w):
        raise UserError(f"pixel ({r}, {c}) is outside the {h}x{w} image; valid rows 0..{h - 1}, cols 0..{w - 1}")


def backproject(pixels: np.ndarray, depth: np.ndarray, K: np.ndarray, extrinsic: np.ndarray) -> np.ndarray:
    """(N, 2) (row, col) pixels with (N,) depths in metres -> (N, 3) world points."""
    pixels = np.asarray(pixels, dtype=np.float64)
    uv1 = np.stack([pixels[:, 1] + 0.5, pixels[:, 0] + 0.5, np.ones(len(pixels))], axis=1)
    cam = (np.linalg.inv(K) @ uv1.T).T * np.asarray(depth, dtype=np.float64)[:, None]
    R, t = extrinsic[:, :3], extrinsic[:, 3]
    return (cam - t) @ R          # R^T (x - t), row-wise


def project(points: np.ndarray, K: np.ndarray, extrinsic: np.ndarray) -> np.ndarray:
    """(N, 3) world points -> (N, 2) continuous (row, col) image coordinates."""
    points = np.asarray(points, dtype=np.float64)
    cam = points @ extrinsic[:, :3].T + extrinsic[:, 3]
    uvw = cam @ K.T
    uv = uvw[:, :2] / uvw[:, 2:3]
    return np.stack([uv[:, 1] - 0.5, uv[:, 0] - 0.5], axis=1)


def depth_points(frame: Frame, mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pixels (N, 2) of ``mask`` with valid depth and their world points (N, 3)."""
    rows, cols = np.nonzero(mask & (frame.depth > 0))
    pix = np.stack([rows, cols], axis=1)
    if len(pix) == 0:
        return pix, np.zeros((0, 3))
    return pix, backproject(pix, frame.depth[rows, cols], frame.K, frame.extrinsic)
