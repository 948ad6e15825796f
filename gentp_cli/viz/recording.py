"""rerun recordings of episodes: camera images, 3D skill targets and predicates over time.

Entity paths: ``world/camera/{rgb,depth,segmentation}``, ``world/objects/<name>`` (boxes),
``world/skill/target`` (the 3D skill parameter), ``episode/log`` (skills and outcomes),
``predicates/<atom>`` (0/1 scalars). Timelines: ``episode`` and ``step``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr


from ..sim.camera import Frame
from .stream import open_rrd


class EpisodeRecorder:
    """Streams episodes to an ``.rrd`` file (written as it goes, complete on :meth:`close`)."""

    def __init__(self, path: Path, application: str = "gentp"):
        self.path = Path(path)
        self.rec = open_rrd(self.path, application)
        self.rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)

    def _time(self, episode: int, step: int) -> None:
        self.rec.set_time("episode", sequence=episode)
        self.rec.set_time("step", sequence=episode * 1000 + step)

    def frame(self, episode: int, step: int, frame: Frame, boxes: dict | None = None) -> None:
        """Log one observation (and optionally the objects' world boxes)."""
        self._time(episode, step)
        self.rec.log("world/camera/rgb", rr.Image(frame.rgb))
        self.rec.log("world/camera/depth", rr.DepthImage(frame.depth, meter=1.0))
        self.rec.log("world/camera/segmentation", rr.SegmentationImage(frame.seg))
        for name, box in (boxes or {}).items():
            lo, hi = np.asarray(box.lo), np.asarray(box.hi)
            self.rec.log(f"world/objects/{name}", rr.Boxes3D(centers=[(lo + hi) / 2], sizes=[hi - lo], labels=[name]))

    def skill(self, episode: int, step: int, skill: str, pixel, point, success: bool, reason: str) -> None:
        """Log a skill's 3D target and outcome."""
        self._time(episode, step)
        if point is not None:
            self.rec.log("world/skill/target", rr.Points3D([point], radii=[0.01], labels=[skill],
                                                            colors=[(40, 200, 40) if success else (220, 40, 40)]))
        self.rec.log("episode/log", rr.TextLog(f"{skill} at pixel {tuple(pixel)}: {'ok' if success else reason}"))

    def predicates(self, episode: int, step: int, truth: dict[str, bool], only: list[str] | None = None) -> None:
        """Log predicates as 0/1 scalars (all of them, or those in ``only``)."""
        self._time(episode, step)
        for key, value in truth.items():
            if only is None or key in only:
                self.rec.log(f"predicates/{key}", rr.Scalars(float(value)))

    def text(self, episode: int, step: int, message: str) -> None:
        self._time(episode, step)
        self.rec.log("episode/log", rr.TextLog(message))

    def close(self) -> None:
        self.rec.flush()
        self.rec.disconnect()
