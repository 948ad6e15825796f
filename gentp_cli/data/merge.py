"""``gentp data merge PART... --out DIR``: join the parts of a dataset made with ``--shard i/n``
on several machines (or folders) into one dataset.

The parts must be the same dataset (kind, schema, config) and together hold every planned
shard; each shard is checked against its sha256, copied (hard-linked when possible) into
``DIR`` and listed in one manifest.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import click

from ..errors import UserError
from ..provenance import now_iso
from .manifest import Manifest, load_manifest
from .reader import check_shard
from .schema import MANIFEST


def _place(src: Path, dst: Path) -> None:
    dst.parent.mkdir(parents=True, exist_ok=True)
    try:
        os.link(src, dst)
    except OSError:
        shutil.copyfile(src, dst)


def _joined(parts: list[Path]) -> Manifest:
    """One manifest holding every part's finished shards; UserError when parts disagree or miss shards."""
    mans = [load_manifest(p) for p in parts]
    first = mans[0]
    base = Manifest(kind=first.kind, config=first.config, preset=first.preset, plan=first.plan)
    for p, m in zip(parts, mans):
        diff = base.difference(Manifest(kind=m.kind, config=m.config, preset=m.preset, plan=m.plan))
        if diff:
            raise UserError(f"{p} is a different dataset from {parts[0]} ({diff}); merge only parts of one dataset")
        for file, rec in m.shards.items():
            known = base.shards.get(file)
            if known is not None and known["sha256"] != rec["sha256"]:
                raise UserError(f"shard {file} differs between the parts ({p} and another); regenerate one of them")
            base.shards[file] = {**rec, "_from": str(p)}
        base.revisions += [r for r in m.revisions if r not in base.revisions]
    missing = [j.file for j in base.plan if j.file not in base.shards]
    if missing:
        raise UserError(f"the parts miss {len(missing)} of {len(base.plan)} shards (first: {missing[0]}); "
                        "finish every --shard i/n run (with --resume) before merging")
    return base


def run_merge(parts: list[Path], out: Path) -> Manifest:
    """Join ``parts`` into the dataset folder ``out``."""
    if not parts:
        raise UserError("give at least one dataset part folder to merge")
    out = Path(out)
    if (out / MANIFEST).exists() or (out.exists() and any(out.iterdir())):
        raise UserError(f"{out} is not empty; merge into a new folder")
    man = _joined([Path(p) for p in parts])
    for file, rec in man.shards.items():
        src = Path(rec.pop("_from"))
        _place(check_shard(src, rec), out / file)
    man.created_at = man.updated_at = now_iso()
    man.save(out)
    counts = man.counts()
    click.echo(f"merged {len(parts)} parts into {out}: " + ", ".join(f"{s} {n}" for s, n in counts["items"].items())
               + f" in {counts['shards']} shards")
    return man
