"""``manifest.json`` of a dataset: what it is (kind, config, seed, schema), how it was made
(revision, times), its shard plan and the finished shards with their sha256.

The manifest is rewritten atomically after every finished shard, so it always lists exactly
the shards that are complete on disk; a run is ``complete`` when every planned shard is.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from ..errors import UserError
from ..provenance import git_revision, now_iso, write_json
from .schema import KINDS, MANIFEST, SCHEMA_VERSION


@dataclass(frozen=True)
class ShardJob:
    """One planned shard: items ``start:stop`` of ``split`` (frames or trajectories)."""

    split: str
    index: int
    start: int
    stop: int
    ordinal: int            # position in the whole plan (what --shard i/n and workers split)

    @property
    def file(self) -> str:
        return f"{self.split}/shard_{self.index:05d}.h5"


@dataclass
class Manifest:
    """The manifest of one dataset folder (see the module docstring)."""

    kind: str
    config: dict[str, Any]
    preset: str
    plan: list[ShardJob]
    shard_of: tuple[int, int] | None = None
    shards: dict[str, dict[str, Any]] = field(default_factory=dict)    # file -> finished record
    schema_version: int = SCHEMA_VERSION
    revisions: list[str] = field(default_factory=list)
    created_at: str = field(default_factory=now_iso)
    updated_at: str = field(default_factory=now_iso)

    # -------------------------------------------------------------------------- identity
    def identity(self) -> dict[str, Any]:
        """What makes two runs the same dataset: kind, schema, config and the shard subset."""
        return {"kind": self.kind, "schema_version": self.schema_version, "config": self.config,
                "shard_of": list(self.shard_of) if self.shard_of else None}

    def difference(self, other: "Manifest") -> str | None:
        """A short description of how ``other`` is a different dataset, or None if it is the same."""
        a, b = self.identity(), other.identity()
        for key in ("kind", "schema_version", "shard_of"):
            if a[key] != b[key]:
                return f"{key} {a[key]!r} vs {b[key]!r}"
        diff = [k for k in sorted(set(a["config"]) | set(b["config"])) if a["config"].get(k) != b["config"].get(k)]
        if diff:
            k = diff[0]
            return f"config {k} = {a['config'].get(k)!r} vs {b['config'].get(k)!r}" + (
                f" (and {len(diff) - 1} more)" if len(diff) > 1 else "")
        return None

    # -------------------------------------------------------------------------- progress
    def assigned(self) -> list[ShardJob]:
        """The planned shards this run makes (all, or those of ``--shard i/n``)."""
        if self.shard_of is None:
            return list(self.plan)
        i, n = self.shard_of
        return [j for j in self.plan if j.ordinal % n == i]

    @property
    def complete(self) -> bool:
        return all(j.file in self.shards for j in self.assigned())

    def finish(self, job: ShardJob, record: dict[str, Any]) -> None:
        """Record a finished shard."""
        self.shards[job.file] = {"file": job.file, "split": job.split, "index": job.index, "start": job.start,
                                 "stop": job.stop, **record}
        self.updated_at = now_iso()

    def counts(self) -> dict[str, Any]:
        """Items per split and the summed shard statistics of the finished shards."""
        items: dict[str, int] = {}
        stats: dict[str, Any] = {}
        for rec in self.records():
            items[rec["split"]] = items.get(rec["split"], 0) + rec["items"]
            stats = add_stats(stats, rec.get("stats", {}))
        planned: dict[str, int] = {}
        for j in self.assigned():
            planned[j.split] = planned.get(j.split, 0) + j.stop - j.start
        return {"items": items, "planned": planned, "shards": len(self.shards), "shards_planned": len(self.assigned()),
                **stats}

    def records(self) -> list[dict[str, Any]]:
        """Finished shard records in plan order."""
        order = {j.file: j.ordinal for j in self.plan}
        return sorted(self.shards.values(), key=lambda r: order.get(r["file"], 1 << 30))

    # -------------------------------------------------------------------------- files
    def to_json(self) -> dict[str, Any]:
        return {"kind": self.kind, "schema_version": self.schema_version, "preset": self.preset,
                "seed": self.config.get("seed"), "config": self.config,
                "shard_of": list(self.shard_of) if self.shard_of else None, "complete": self.complete,
                "counts": self.counts(), "revision": self.revisions[-1] if self.revisions else git_revision(),
                "revisions": self.revisions, "created_at": self.created_at, "updated_at": self.updated_at,
                "plan": [asdict(j) for j in self.plan], "shards": self.records()}

    def save(self, root: Path) -> None:
        write_json(Path(root) / MANIFEST, self.to_json())

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> "Manifest":
        return cls(kind=data["kind"], config=data["config"], preset=data.get("preset", ""),
                   plan=[ShardJob(**j) for j in data["plan"]],
                   shard_of=tuple(data["shard_of"]) if data.get("shard_of") else None,
                   shards={r["file"]: r for r in data.get("shards", [])}, schema_version=data["schema_version"],
                   revisions=list(data.get("revisions", [])), created_at=data.get("created_at", ""),
                   updated_at=data.get("updated_at", ""))


def load_manifest(root: Path) -> Manifest:
    """The manifest of the dataset folder ``root``; UserError when missing, unreadable or foreign."""
    path = Path(root) / MANIFEST
    if not path.is_file():
        raise UserError(f"{root} is not a gentp dataset: it has no {MANIFEST}")
    try:
        data = json.loads(path.read_text())
        if data.get("kind") not in KINDS:
            raise UserError(f"{path} has kind {data.get('kind')!r}; valid: {', '.join(KINDS)}")
        if data.get("schema_version") != SCHEMA_VERSION:
            raise UserError(f"{path} has schema version {data.get('schema_version')!r}; this gentp reads "
                            f"{SCHEMA_VERSION}: regenerate the dataset")
        return Manifest.from_json(data)
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise UserError(f"{path} is unreadable or malformed ({type(e).__name__}: {e}); regenerate the dataset") \
            from None


def add_stats(a: Any, b: Any) -> Any:
    """Element-wise sum of nested dicts / lists of numbers (shard statistics)."""
    if isinstance(a, dict) or isinstance(b, dict):
        a, b = a or {}, b or {}
        return {k: add_stats(a.get(k), b.get(k)) for k in sorted(set(a) | set(b))}
    if isinstance(a, list) or isinstance(b, list):
        a, b = a or [0] * len(b), b or [0] * len(a)
        return [add_stats(x, y) for x, y in zip(a, b)]
    return (a or 0) + (b or 0)
