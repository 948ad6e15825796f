"""Deterministic HDF5 writing: the same arrays give a byte-identical file.

No object timestamps (``track_times=False``), fixed chunking, gzip (zlib is deterministic),
creation order tracked, and no wall-clock attributes. A shard is written to ``<name>.partial``
and renamed into place only when complete, so a killed run never leaves a shard that looks
finished.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Mapping

import h5py
import numpy as np

from ..provenance import sha256_file
from .schema import IMAGE_KEYS, PARTIAL

GZIP_LEVEL = 4


def put(group: h5py.Group, key: str, array: Any, attrs: Mapping[str, Any] | None = None) -> h5py.Dataset:
    """Create dataset ``key`` (``a/b`` makes group ``a``) under ``group``; images get gzip by frame."""
    array = np.asarray(array)
    parent, _, name = key.rpartition("/")
    g = group.require_group(parent) if parent else group
    kw: dict[str, Any] = {"track_times": False}
    if key in IMAGE_KEYS and array.ndim >= 3:
        kw.update(compression="gzip", compression_opts=GZIP_LEVEL, shuffle=True,
                  chunks=(1,) + array.shape[1:])
    ds = g.create_dataset(name, data=array, **kw)
    for k, v in (attrs or {}).items():
        ds.attrs[k] = v
    return ds


def put_all(group: h5py.Group, arrays: Mapping[str, Any]) -> None:
    """:func:`put` every ``key -> array`` in insertion order."""
    for key, arr in arrays.items():
        put(group, key, arr)


def _open_new(path: Path) -> h5py.File:
    return h5py.File(path, "w", libver="latest", track_order=True)


def write_file(path: Path, fill) -> tuple[str, int]:
    """Write ``path`` atomically: ``fill(h5py.File)`` writes the content into ``<path>.partial``,
    which is flushed, synced and renamed. Returns (sha256, bytes) of the finished file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + PARTIAL)
    if tmp.exists():
        tmp.unlink()
    with _open_new(tmp) as f:
        fill(f)
    with open(tmp, "rb+") as fh:
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    return sha256_file(path), path.stat().st_size


def decode(array: np.ndarray) -> list[str]:
    """Fixed-length byte strings -> Python strings."""
    return [v.decode() if isinstance(v, bytes) else str(v) for v in np.asarray(array).tolist()]
