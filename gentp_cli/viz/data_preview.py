"""A rerun preview of a dataset: a few samples beside the data (``<dataset>/preview.rrd``).

Entity paths: ``data/camera/rgb`` (whole sequence via ``send_columns``), ``data/camera/depth``,
``data/camera/objects`` (a segmentation image of the name slots, labelled), ``data/labels``
(the true atoms as text), ``data/camera/skill`` (the skill pixel) and ``data/log`` (exploration: the skill, its
target pixel and outcome). Timelines: ``sample`` (pretraining frames), ``step`` and ``episode``
(exploration states).
"""

from __future__ import annotations

from itertools import islice
from pathlib import Path

import numpy as np
import rerun as rr

from ..data.labels import truth_from_dense
from .stream import open_rrd


def _objects_image(s: dict) -> np.ndarray:
    """(H, W) uint16: slot + 1 where a name's mask is, 0 elsewhere (objects drawn over fixtures)."""
    img = np.zeros(s["masks"].shape[1:], dtype=np.uint16)
    for i in reversed(range(len(s["names"]))):
        img[s["masks"][i] & (img == 0)] = i + 1
    return img


def _log_point(rec: rr.RecordingStream, s: dict) -> None:
    names = s["names"]
    rec.log("data/camera/depth", rr.DepthImage(s["depth"], meter=1.0))
    rec.log("data/camera/objects", rr.AnnotationContext([(i + 1, n) for i, n in enumerate(names)]))
    rec.log("data/camera/objects", rr.SegmentationImage(_objects_image(s)))
    true = [k for k, v in truth_from_dense(s["unary"], s["binary"], names).items() if v]
    objects = ", ".join(f"{n} ({c}: {i})" for n, c, i in zip(names, s["categories"], s["instances"]) if c != "fixture")
    rec.log("data/labels", rr.TextDocument(f"objects: {objects}\n\ntrue atoms:\n" + "\n".join(true)))


def _send_rgb(rec: rr.RecordingStream, timeline: str, times: list[int], rgbs: list[np.ndarray]) -> None:
    h, w, _ = rgbs[0].shape
    fmt = rr.components.ImageFormat(width=w, height=h, color_model="RGB", channel_datatype="U8")
    rec.log("data/camera/rgb", rr.Image.from_fields(format=fmt), static=True)
    rec.send_columns("data/camera/rgb", indexes=[rr.TimeColumn(timeline, sequence=times)],
                     columns=rr.Image.columns(buffer=np.stack(rgbs).reshape(len(rgbs), -1)))


def _pretrain(rec: rr.RecordingStream, ds, n: int) -> None:
    frames = list(islice(ds.frames(ds.splits[0]), n))
    for k, s in enumerate(frames):
        rec.set_time("sample", sequence=k)
        _log_point(rec, s)
    if frames:
        _send_rgb(rec, "sample", list(range(len(frames))), [s["rgb"] for s in frames])


def _explore(rec: rr.RecordingStream, ds, n: int) -> None:
    times, rgbs = [], []
    for e, traj in enumerate(islice(ds.trajectories(), max(1, n // 8))):
        for t, s in enumerate(traj["states"]):
            step = e * 1000 + t
            rec.set_time("episode", sequence=e)
            rec.set_time("step", sequence=step)
            _log_point(rec, s)
            times.append(step)
            rgbs.append(s["rgb"])
            if t < len(traj["skills"]):
                r, c = (int(v) for v in traj["pixels"][t])
                ok = bool(traj["success"][t])
                rec.log("data/camera/skill", rr.Points2D([[c + 0.5, r + 0.5]], radii=[2.0], labels=[traj["skills"][t]],
                                                        colors=[(40, 200, 40) if ok else (220, 40, 40)]))
                rec.log("data/log", rr.TextLog(f"traj {traj['episode_id']} ({traj['layout']}) step {t}: "
                                               f"{traj['skills'][t]} {traj['targets'][t]} at ({r}, {c}): "
                                               f"{traj['reasons'][t]}"))
    if rgbs:
        _send_rgb(rec, "step", times, rgbs)


def write_preview(ds, path: Path, samples: int = 16) -> Path:
    """Log up to ``samples`` frames (pretrain) or the states of a few trajectories (explore)."""
    path = Path(path)
    rec = open_rrd(path, f"gentp-data-{ds.kind}", recording_id=f"{ds.kind}-{path.parent.name}")
    (_pretrain if ds.kind == "pretrain" else _explore)(rec, ds, samples)
    rec.flush()
    rec.disconnect()
    return path
