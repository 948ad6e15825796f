"""One step of an experiment chain and the manifest check that says it is finished.

A step is a ``gentp`` command line and the folder it writes. It counts as done only when that
folder's own manifest says so *and* matches what the step asks for (preset, method, seed, task,
trial count...): a folder left by another preset, a killed run or a damaged file is redone, not
skipped. Checks read manifests and checksums, never re-run anything.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..provenance import read_jsonl, sha256_file

#: What a step writes, which decides how "done" is checked.
KINDS = ("assets", "data", "model", "eval", "search_time", "report")


@dataclass(frozen=True)
class Step:
    """``gentp <args>`` writing ``out``; ``expect`` holds the manifest fields it must find there."""

    name: str
    kind: str
    args: tuple[str, ...]
    out: Path
    expect: dict[str, Any] = field(default_factory=dict)
    resume_flag: bool = False
    """Add ``--resume`` when ``out`` already holds a started run (data and training steps)."""

    def argv(self, fresh: bool = False) -> list[str]:
        """The command line to run now (``--resume`` added when there is something to continue and
        ``fresh`` is False)."""
        started = not fresh and self.out.exists() and any(self.out.iterdir())
        return [*self.args, *(["--resume"] if self.resume_flag and started else [])]


def _json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def _assets_done(step: Step) -> bool:
    m = _json(step.out / "manifest.json")
    return isinstance(m, dict) and bool(m.get("instances"))


def _data_done(step: Step) -> bool:
    """Complete manifest of the right kind/preset/task, every shard present with its recorded size."""
    m = _json(step.out / "manifest.json")
    if not isinstance(m, dict) or not m.get("complete"):
        return False
    if not _manifest_matches(m, step.expect):
        return False
    return all((step.out / s["file"]).is_file() and (step.out / s["file"]).stat().st_size == s["bytes"]
               for s in m.get("shards", []))


def _manifest_matches(m: dict, expect: dict) -> bool:
    """Does a dataset manifest have every expected field (top level or in its config; a config field
    added since the manifest was written counts with the value every dataset then had)?"""
    from ..data.shards import ADDED_CONFIG
    cfg = {**ADDED_CONFIG.get(m.get("kind"), {}), **(m.get("config") or {})}
    return all(m.get(k, cfg.get(k)) == v for k, v in expect.items())


def _config_matches(flat: dict, expect: dict) -> bool:
    """Does a checkpoint's flattened config have every expected field?"""
    return all(flat.get(k) == v for k, v in expect.items())


def _flat_config(out: Path) -> dict | None:
    """A checkpoint folder's config.json with its training fields lifted to the top (None if absent)."""
    from ..train.config import ADDED_TRAIN_FIELDS
    c = _json(out / "config.json")
    if not isinstance(c, dict):
        return None
    return {**ADDED_TRAIN_FIELDS, **(c.get("train") or {}), **c}


def _model_done(step: Step) -> bool:
    """A finished checkpoint: manifest checksums hold, and its config has the expected fields
    (method, preset, seed, task and every hyperparameter of the preset), and its training data
    has not been regenerated since."""
    m, flat = _json(step.out / "manifest.json"), _flat_config(step.out)
    if not isinstance(m, dict) or flat is None:
        return False
    for name, digest in (m.get("files") or {}).items():
        if not (step.out / name).is_file() or sha256_file(step.out / name) != digest:
            return False
    return bool(m.get("files")) and _config_matches(flat, step.expect) and not _data_changed(flat, step.out) \
        and not _rep_changed(flat, step.out)


def recorded_path(path: str, out: Path) -> Path:
    """A path a checkpoint in ``out`` recorded, as it is found now: a relative one (recorded as the
    command line gave it) is taken from the working directory, or else from the first folder above
    ``out`` that holds it, so that a chain checked from another directory finds the same dataset
    (a model recorded as ``runs/reproduce-small/...`` would otherwise look trained on other data)."""
    p = Path(path)
    if p.is_absolute() or p.exists():
        return p
    return next((a / p for a in out.resolve().parents if (a / p).exists()), p)


def _data_changed(flat: dict, out: Path) -> bool:
    """Was the dataset a checkpoint in ``out`` was trained on regenerated since (its content checksum
    differs)? Checkpoints written before the checksum was recorded are not checked."""
    ref = flat.get("data") if isinstance(flat.get("data"), dict) else {}
    want = ref.get("content_sha256")
    from ..train.checkpoint import data_content_sha256     # torch: only once a step is checked
    return bool(want) and data_content_sha256(recorded_path(ref.get("root", ""), out)) != want


def _rep_changed(flat: dict, out: Path) -> bool:
    """Was the frozen representation a checkpoint in ``out`` was trained on retrained since? By the
    checksum of its weights the checkpoint recorded; for one written before the checksum, by the
    representation's weights being newer than the checkpoint's (a representation retrained on new
    pretraining frames left the Rearrangement models of the thirty-ninth session counted as done)."""
    ref = flat.get("representation") if isinstance(flat.get("representation"), dict) else None
    if not ref:
        return False
    from ..train.checkpoint import MODEL, model_digest
    rep = recorded_path(ref.get("path", ""), out)
    if ref.get("model_sha256"):
        return model_digest(rep) != ref["model_sha256"]
    mine = [p.stat().st_mtime for p in (out / MODEL, out / "last" / MODEL) if p.is_file()]
    if not mine:
        return False
    return not (rep / MODEL).is_file() or (rep / MODEL).stat().st_mtime > max(mine)


def is_stale(step: Step) -> bool:
    """Does ``step.out`` hold a dataset or run (finished or not) made with other settings than the
    step asks for, or a model trained on data regenerated or on a representation retrained since?

    Such an output can neither be skipped nor resumed (e.g. after a preset's hyperparameters or a
    task spec changed)."""
    if step.kind == "model":
        flat = _flat_config(step.out)
        return flat is not None and (not _config_matches(flat, step.expect) or _data_changed(flat, step.out)
                                     or _rep_changed(flat, step.out))
    if step.kind == "data":
        m = _json(step.out / "manifest.json")
        return isinstance(m, dict) and not _manifest_matches(m, step.expect)
    return False


def set_aside(out: Path) -> Path:
    """Rename ``out`` to the first free ``<out>.stale-<n>`` (nothing is deleted); the new path."""
    n = 1
    while out.with_name(f"{out.name}.stale-{n}").exists():
        n += 1
    dest = out.with_name(f"{out.name}.stale-{n}")
    out.rename(dest)
    return dest


def _eval_done(step: Step) -> bool:
    """Every expected trial id is in trials.jsonl, run on the model now in its folder (same weights
    checksum) with the expected search settings, and summary.json was written after them."""
    from ..plan.evaluate import current_trials, same_settings
    want, settings = set(step.expect.get("ids", ())), step.expect.get("settings")
    path = step.out / "trials.jsonl"
    got = {t.get("id") for t in current_trials(read_jsonl(path)) if settings is None or same_settings(t, settings)} \
        if path.is_file() else set()
    return (step.out / "summary.json").is_file() and want <= got


def _search_time_done(step: Step) -> bool:
    """search_time.json has the expected rollouts, limit and model, measured on the weights now in
    the model's folder (a measurement without the checksum is redone)."""
    from ..train.checkpoint import model_digest
    d = _json(step.out / "search_time.json")
    return (isinstance(d, dict) and all(d.get(k) == v for k, v in step.expect.items())
            and d.get("model_sha256") is not None and d.get("model_sha256") == model_digest(Path(d.get("model", ""))))


def is_done(step: Step) -> bool:
    """True when ``step``'s output is finished and matches it (reports are always rewritten)."""
    return {"assets": _assets_done, "data": _data_done, "model": _model_done, "eval": _eval_done,
            "search_time": _search_time_done, "report": lambda s: False}[step.kind](step)
