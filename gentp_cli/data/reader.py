"""The one reader of gentp datasets (training, ``data inspect`` and the preview use it).

:func:`open_dataset` checks the manifest (kind, schema version, completeness) and every
shard's size and sha256 before anything is read, and raises a one-line UserError naming the
shard that is missing, truncated or corrupt: partial data is never used silently.

Samples are plain dicts with the padding removed (``n`` = names present):
``rgb`` (H, W, 3) uint8, ``depth`` (H, W) float32 metres, ``seg`` (H, W) int32,
``masks`` (n, H, W) bool, ``names`` / ``categories`` / ``instances`` (n lists of str),
``unary`` (n, U) int8, ``binary`` (n, n, B) int8, ``poses`` (n, 7), ``boxes`` (n, 2, 3),
``flags`` (n, 2), ``contacts`` (n, n), ``held`` (int, -1 none), ``K`` (3, 3), ``extrinsic`` (3, 4).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Iterator

import h5py
import numpy as np

from ..errors import UserError
from ..provenance import sha256_file
from .h5io import decode
from .manifest import Manifest, load_manifest
from .schema import DEPTH_SCALE, SKILLS

_SAMPLE_KEYS = {"obs/rgb": "rgb", "obs/seg": "seg", "obs/masks": "masks", "camera/K": "K",
                "camera/extrinsic": "extrinsic", "state/poses": "poses", "state/boxes": "boxes",
                "state/flags": "flags", "state/contacts": "contacts", "labels/unary": "unary",
                "labels/binary": "binary"}


def check_shard(root: Path, rec: dict[str, Any]) -> Path:
    """The shard's path after checking that it exists with the recorded size and sha256."""
    path = Path(root) / rec["file"]
    where = f"shard {rec['file']} of dataset {root}"
    if not path.is_file():
        raise UserError(f"{where} is missing; regenerate it with the same command and --resume")
    size = path.stat().st_size
    if size != rec["bytes"]:
        raise UserError(f"{where} is truncated or altered ({size} bytes, manifest says {rec['bytes']}); "
                        "regenerate it with the same command and --resume")
    if sha256_file(path) != rec["sha256"]:
        raise UserError(f"{where} is corrupt (sha256 differs from the manifest); regenerate it with the same "
                        "command and --resume")
    return path


class Dataset:
    """A checked dataset folder: its manifest and read access to its shards."""

    def __init__(self, root: Path, manifest: Manifest):
        self.root = Path(root)
        self.manifest = manifest

    @property
    def kind(self) -> str:
        return self.manifest.kind

    @property
    def config(self) -> dict[str, Any]:
        return self.manifest.config

    @property
    def splits(self) -> list[str]:
        return list(dict.fromkeys(r["split"] for r in self.manifest.records()))

    def records(self, split: str | None = None) -> list[dict[str, Any]]:
        """Shard records (plan order), optionally of one split."""
        return [r for r in self.manifest.records() if split is None or r["split"] == split]

    def open(self, rec: dict[str, Any]) -> h5py.File:
        """The shard as an open (read-only) HDF5 file."""
        try:
            return h5py.File(self.root / rec["file"], "r")
        except OSError as e:
            raise UserError(f"shard {rec['file']} of dataset {self.root} is unreadable ({e}); regenerate it") from None

    def __len__(self) -> int:
        return sum(r["items"] for r in self.records())

    # ---------------------------------------------------------------------------- pretrain
    def frames(self, split: str = "train") -> Iterator[dict[str, Any]]:
        """Every frame of a pretraining split, in order."""
        self._need("pretrain")
        for rec in self.records(split):
            with self.open(rec) as h5:
                arrays = {k: h5[k][()] for k in _point_keys(h5)}
                for f in range(rec["stop"] - rec["start"]):
                    s = sample({k: v[f] for k, v in arrays.items()})
                    s.update(split=split, index=rec["start"] + f, scene=int(arrays["frames/scene"][f]))
                    yield s

    def load(self, split: str, keys: tuple[str, ...]) -> dict[str, np.ndarray]:
        """Whole arrays of a pretraining split, concatenated over shards (e.g. for training)."""
        self._need("pretrain")
        out: dict[str, list[np.ndarray]] = {k: [] for k in keys}
        for rec in self.records(split):
            with self.open(rec) as h5:
                for k in keys:
                    out[k].append(h5[k][()])
        return {k: np.concatenate(v) if v else np.zeros((0,)) for k, v in out.items()}

    # ---------------------------------------------------------------------------- explore
    def trajectories(self, layout: str | None = None, per_layout: int | None = None) -> Iterator[dict[str, Any]]:
        """Exploration trajectories in order; optionally of one layout, or the first
        ``per_layout`` of each layout (the sample-efficiency subsets)."""
        self._need("explore")
        taken: dict[str, int] = {}
        for rec in self.records():
            with self.open(rec) as h5:
                for i in range(rec["start"], rec["stop"]):
                    g = h5[f"traj_{i}"]
                    lay = str(g.attrs["layout"])
                    if (layout is not None and lay != layout) or (per_layout is not None
                                                                  and taken.get(lay, 0) >= per_layout):
                        continue
                    taken[lay] = taken.get(lay, 0) + 1
                    yield trajectory(g)

    def _need(self, kind: str) -> None:
        if self.kind != kind:
            raise UserError(f"dataset {self.root} is a {self.kind} dataset; this needs a {kind} dataset")


def _point_keys(h5: h5py.File) -> list[str]:
    out = []
    h5.visit(lambda name: out.append(name) if isinstance(h5[name], h5py.Dataset) else None)
    return out


def sample(a: dict[str, np.ndarray]) -> dict[str, Any]:
    """One time point's arrays (schema keys) -> a sample dict without padding."""
    names = [n for n in decode(a["objects/names"]) if n]
    n = len(names)
    s: dict[str, Any] = {"names": names, "categories": decode(a["objects/categories"])[:n],
                         "instances": decode(a["objects/instances"])[:n],
                         "depth": a["obs/depth"].astype(np.float32) / DEPTH_SCALE, "held": int(a["state/held"])}
    for key, name in _SAMPLE_KEYS.items():
        v = a[key]
        if name in ("masks", "poses", "boxes", "flags", "unary"):
            v = v[:n]
        elif name in ("contacts", "binary"):
            v = v[:n, :n]
        s[name] = v
    return s


def trajectory(g: h5py.Group) -> dict[str, Any]:
    """A ``traj_<i>`` group -> dict: ``states`` (T + 1 samples), ``actions`` and outcomes."""
    arrays = {k: g[k][()] for k in _point_keys(g)}
    T = len(arrays["success"])
    objects = {k: arrays[k] for k in ("objects/names", "objects/categories", "objects/instances")}
    states = [sample({**{k: v[t] for k, v in arrays.items() if v.ndim and len(v) == T + 1
                         and not k.startswith("objects/")}, **objects}) for t in range(T + 1)]
    names = states[0]["names"]
    return {"episode_id": int(g.attrs["episode_id"]), "seed": int(g.attrs["seed"]), "layout": str(g.attrs["layout"]),
            "states": states, "skills": [SKILLS[int(s)] for s in arrays["actions/skill"]],
            "targets": [names[int(t)] for t in arrays["actions/target"]], "pixels": arrays["actions/pixel"],
            "points": arrays["actions/point"], "success": arrays["success"], "reasons": decode(arrays["reason"]),
            "predicates": arrays["predicates"], "atoms": decode(g["predicates"].attrs["atoms"]),
            "start_flags": [f for f in str(g.attrs.get("start_flags", "")).split(",") if f]}


def open_dataset(root: Path, kind: str | None = None, verify: bool = True) -> Dataset:
    """A checked dataset at ``root``; UserError for a missing, foreign, unfinished or damaged one."""
    root = Path(root)
    if not root.is_dir():
        raise UserError(f"no dataset at {root}: the folder does not exist")
    man = load_manifest(root)
    if kind is not None and man.kind != kind:
        raise UserError(f"dataset {root} is a {man.kind} dataset; this needs a {kind} dataset")
    if man.shard_of is not None:
        i, n = man.shard_of
        raise UserError(f"dataset {root} is part {i}/{n} of a dataset; join the parts with `gentp data merge`")
    if not man.complete:
        raise UserError(f"dataset {root} is unfinished ({len(man.shards)} of {len(man.assigned())} shards); "
                        "finish it with the same gen-data command and --resume")
    if verify:
        for rec in man.records():
            check_shard(root, rec)
    return Dataset(root, man)
