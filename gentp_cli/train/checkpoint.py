"""Checkpoint folders: the model as safetensors, config, metrics and manifest beside it.

A run folder ``OUT`` holds::

    model.safetensors  config.json  metrics.json  manifest.json   the best-on-validation model
    best/model.safetensors  best/metrics.json                      (the same, kept while training)
    last/model.safetensors  last/state.pt                          resume: optimizer, RNG, epoch, history
    train.rrd                                                      the rerun recording

``state.pt`` holds only tensors, numbers and strings and is read with ``weights_only=True``.
``config.json`` says ``kind`` (representation / transition), ``method``, the predicate
vocabulary, the skills, the full model and training configs and the data manifest's sha256.
"""

from __future__ import annotations

import hashlib
import io
import json
from pathlib import Path
from typing import Any

import torch
from safetensors.torch import load as st_load
from safetensors.torch import save as st_save

from ..data.schema import SKILLS
from ..errors import UserError
from ..provenance import atomic_write_bytes, git_revision, now_iso, sha256_file, write_json
from ..symbols import BINARY, UNARY
from .config import ADDED_TRAIN_FIELDS

MODEL = "model.safetensors"
CONFIG = "config.json"
METRICS = "metrics.json"
MANIFEST = "manifest.json"
STATE = "state.pt"
#: Training fields that say how or where a run executes, not what it computes: a resumed run may change them.
RUN_ONLY = ("epochs", "threads", "device", "record")


def vocabulary() -> dict[str, list[str]]:
    """The predicate vocabulary and skills this gentp was built with."""
    return {"unary": list(UNARY), "binary": list(BINARY), "skills": list(SKILLS)}


def save_model(path: Path, model: torch.nn.Module) -> None:
    """Atomically write ``model``'s state dict as safetensors."""
    sd = {k: v.detach().cpu().contiguous() for k, v in model.state_dict().items()}
    atomic_write_bytes(Path(path), st_save(sd))


def load_model(path: Path, model: torch.nn.Module) -> None:
    """Load safetensors at ``path`` into ``model`` (strict); UserError when missing or foreign."""
    path = Path(path)
    if not path.is_file():
        raise UserError(f"checkpoint file {path} is missing")
    try:
        sd = st_load(path.read_bytes())
        model.load_state_dict(sd, strict=True)
    except (RuntimeError, ValueError, OSError) as e:
        first = str(e).strip().splitlines()[0][:200] if str(e).strip() else type(e).__name__
        raise UserError(f"checkpoint {path} does not fit this model ({first}); train it again with this gentp") \
            from None


def read_config(folder: Path, kind: str | None = None, methods: tuple[str, ...] | None = None,
                purpose: str = "here") -> dict[str, Any]:
    """A checkpoint folder's config.json, checked: it exists, is of ``kind``, of one of ``methods``
    and has this gentp's predicate vocabulary; UserError otherwise."""
    folder = Path(folder)
    path = folder / CONFIG
    if not folder.is_dir() or not path.is_file() or not (folder / MODEL).is_file():
        raise UserError(f"no checkpoint at {folder}: it needs {CONFIG} and {MODEL} (made by `gentp train ...`)")
    try:
        cfg = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise UserError(f"checkpoint config {path} is unreadable ({e}); train it again") from None
    if kind is not None and cfg.get("kind") != kind:
        raise UserError(f"checkpoint {folder} is a {cfg.get('kind')} checkpoint; this needs a {kind} checkpoint")
    voc = cfg.get("vocabulary")
    if voc != vocabulary():
        raise UserError(f"checkpoint {folder} was trained for predicates {voc}; this gentp has {vocabulary()}")
    if methods is not None and cfg.get("method") not in methods:
        raise UserError(f"checkpoint {folder} is of method '{cfg.get('method')}'; valid {purpose}: {', '.join(methods)}")
    return cfg


def data_ref(root: Path) -> dict[str, Any]:
    """The dataset's folder, its manifest's sha256 and its content checksum (the provenance of a
    checkpoint; see :func:`data_content_sha256`), and the hand tilt its frames were rendered with
    (gen-data --held-tilt), which planning must execute with."""
    man = Path(root) / "manifest.json"
    return {"root": str(root), "manifest_sha256": sha256_file(man) if man.is_file() else "missing",
            "content_sha256": data_content_sha256(root) or "missing", "held_tilt": _manifest_held_tilt(man)}


def _manifest_held_tilt(man: Path) -> float:
    """gen-data --held-tilt of a dataset (0.0 for one written before the option, or unreadable)."""
    try:
        return float((json.loads(man.read_text()).get("config") or {}).get("held_tilt", 0.0))
    except (OSError, ValueError, TypeError):
        return 0.0


def held_tilt_of(config: dict) -> float:
    """The --held-tilt of the data a checkpoint was trained on (0.0 for one trained before it was
    recorded: every dataset then was rendered with the hand pointing down)."""
    return float((config.get("data") or {}).get("held_tilt", 0.0))


def data_content_sha256(root: Path) -> str | None:
    """sha256 over a dataset's shard checksums in manifest order (None without a manifest): it
    changes when the data is regenerated, not when only the manifest's metadata does."""
    try:
        shards = json.loads((Path(root) / "manifest.json").read_text())["shards"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return hashlib.sha256("".join(str(s.get("sha256", "")) for s in shards).encode()).hexdigest()


def write_final(out: Path, config: dict[str, Any], metrics: dict[str, Any], seed: int) -> None:
    """Copy best/ to the top level and write config, metrics and manifest (checksums)."""
    out = Path(out)
    atomic_write_bytes(out / MODEL, (out / "best" / MODEL).read_bytes())
    write_json(out / CONFIG, config)
    write_json(out / METRICS, metrics)
    write_json(out / MANIFEST, {"kind": config["kind"], "method": config.get("method"), "seed": seed,
                                "revision": git_revision(), "written_at": now_iso(),
                                "files": {f: sha256_file(out / f) for f in (MODEL, CONFIG, METRICS)}})


def model_digest(folder: Path) -> str | None:
    """The sha256 of a finished checkpoint's weights, as its manifest records it (None if unfinished)."""
    try:
        return json.loads((Path(folder) / MANIFEST).read_text())["files"][MODEL]
    except (OSError, ValueError, KeyError, TypeError):
        return None


def save_last(out: Path, model: torch.nn.Module, opt: torch.optim.Optimizer, epoch: int,
              history: list[dict[str, float]], best: float, config: dict[str, Any]) -> None:
    """The resume point after ``epoch`` epochs: model, optimizer, RNG, history, best score."""
    last = Path(out) / "last"
    save_model(last / MODEL, model)
    state = {"optimizer": opt.state_dict(), "rng": torch.get_rng_state(), "epoch": epoch, "best": best,
             "history": json.dumps(history), "config": json.dumps(config, sort_keys=True, default=str)}
    if torch.cuda.is_available():
        state["cuda_rng"] = torch.cuda.get_rng_state_all()
    buf = io.BytesIO()
    torch.save(state, buf)
    atomic_write_bytes(last / STATE, buf.getvalue())


def load_last(out: Path, model: torch.nn.Module, opt: torch.optim.Optimizer,
              config: dict[str, Any]) -> tuple[int, list[dict[str, float]], float]:
    """Restore the resume point into ``model`` and ``opt``; returns (epochs done, history, best).
    UserError when the saved run's config differs from ``config``."""
    last = Path(out) / "last"
    try:
        state = torch.load(last / STATE, weights_only=True, map_location="cpu")
    except (OSError, RuntimeError, EOFError) as e:
        raise UserError(f"resume point {last / STATE} is unreadable ({type(e).__name__}); start again without --resume") \
            from None
    saved = json.loads(state["config"])
    now = json.loads(json.dumps(config, sort_keys=True, default=str))
    for c in (saved, now):                     # more epochs may be asked for; where it runs is free
        for k in RUN_ONLY:
            c.get("train", {}).pop(k, None)
    for k, v in ADDED_TRAIN_FIELDS.items():    # a field added since the run started: its old value
        if k in now.get("train", {}) and isinstance(saved.get("train"), dict):
            saved["train"].setdefault(k, v)
    diff = sorted(k for k in set(saved) | set(now) if saved.get(k) != now.get(k) and k != "data")
    was, is_ = (saved.get("data") or {}).get("content_sha256"), (now.get("data") or {}).get("content_sha256")
    if was and is_ and was != is_:
        diff.append("dataset content (it was regenerated since)")
    if diff:
        raise UserError(f"--resume: the run in {out} was started with a different {', '.join(diff)}; "
                        "use the same options or another --out")
    load_model(last / MODEL, model)
    opt.load_state_dict(state["optimizer"])
    torch.set_rng_state(state["rng"])
    if "cuda_rng" in state and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(state["cuda_rng"])
    return int(state["epoch"]), json.loads(state["history"]), float(state["best"])
