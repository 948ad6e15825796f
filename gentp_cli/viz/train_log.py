"""rerun recordings of training runs (the only training code that knows rerun).

Entity paths: ``train/loss/<name>`` (per step), ``val/<metric>`` (per epoch), ``val/masks/<i>``
(true and predicted masks of sample frames), ``val/confusion/<predicate>`` (2x2 tensor: truth x
prediction), ``val/effect/<skill>`` (sample skill-effect maps, norm over channels).
Timelines: ``step`` (optimisation steps) and ``epoch``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr

from .stream import open_rrd


class TrainRecorder:
    """Streams a training run to ``path`` (an ``.rrd`` file)."""

    def __init__(self, path: Path, application: str = "gentp-train"):
        self.path = Path(path)
        self.rec = open_rrd(self.path, application)

    def losses(self, step: int, values: dict[str, float]) -> None:
        self.rec.set_time("step", sequence=step)
        for k, v in values.items():
            self.rec.log(f"train/loss/{k}", rr.Scalars(float(v)))

    def epoch(self, epoch: int, row: dict[str, Any]) -> None:
        self.rec.set_time("epoch", sequence=epoch)
        for k, v in row.items():
            if isinstance(v, (int, float)) and not isinstance(v, bool) and k != "epoch" and np.isfinite(v):
                self.rec.log(f"val/{k}", rr.Scalars(float(v)))

    def masks(self, epoch: int, true: np.ndarray, pred: np.ndarray, rgb: np.ndarray | None = None) -> None:
        """true, pred (N, S, S) in [0, 1]: logged side by side per sample (true | predicted)."""
        self.rec.set_time("epoch", sequence=epoch)
        for i, (t, p) in enumerate(zip(true, pred)):
            img = (np.concatenate([t, p], axis=1) * 255).astype(np.uint8)
            self.rec.log(f"val/masks/{i}", rr.Image(img))
        if rgb is not None:
            self.rec.log("val/masks/frame", rr.Image(rgb))

    def confusion(self, epoch: int, names: tuple[str, ...], conf: np.ndarray) -> None:
        """conf (P, 2, 2) counts [predicate, truth, predicted]."""
        self.rec.set_time("epoch", sequence=epoch)
        for name, c in zip(names, conf):
            self.rec.log(f"val/confusion/{name}", rr.Tensor(c.astype(np.float32), dim_names=["truth", "predicted"]))

    def effect_maps(self, epoch: int, maps: dict[str, np.ndarray]) -> None:
        """skill -> (h, w, d) effect map, logged as its per-pixel feature norm (normalised)."""
        self.rec.set_time("epoch", sequence=epoch)
        for skill, m in maps.items():
            n = np.linalg.norm(m, axis=-1)
            n = n / n.max() if n.max() > 0 else n
            self.rec.log(f"val/effect/{skill}", rr.Image((n * 255).astype(np.uint8)))

    def close(self) -> None:
        self.rec.flush()
        self.rec.disconnect()
