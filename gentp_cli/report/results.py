"""Find and read the results on disk: ``gentp eval`` summaries and ``gentp eval search-time`` files.

Each ``--results`` path may be one results folder or a parent of several (searched recursively).
Success cells are keyed ``(task, method, objects)``; when two folders hold the same cell, the one
with more trials wins (ties: the later path). The cells are of models trained on all the exploration
data: trials of a checkpoint trained on a subset (``--per-layout N``, Fig. 6's points) are read for
the figures and the claims but left out of the cells.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

from ..errors import UserError
from ..provenance import read_jsonl

SUMMARY, TRIALS, SEARCH_TIME = "summary.json", "trials.jsonl", "search_time.json"


@dataclass(frozen=True)
class Cell:
    """One success cell: mean/std over training seeds of the per-seed success rate."""

    mean: float
    std: float
    trials: int
    seeds: int
    preset: str = "unknown"
    source: str = ""
    pooled: bool = False
    """A training seed's trials come from more than one model folder (see ``summarize``)."""


@dataclass
class Results:
    """Everything ``gentp report`` reads from the results folders."""

    cells: dict[tuple[str, str, str], Cell] = field(default_factory=dict)
    trials: list[dict] = field(default_factory=list)
    search_time: dict[str, Any] | None = None
    sources: list[Path] = field(default_factory=list)


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise UserError(f"results file {path} is unreadable ({e}); rerun the command that wrote it") from None


def _checkpoint_per_layout(model: str, cache: dict[str, int | None]) -> int | None:
    if model not in cache:
        try:
            cache[model] = int(json.loads((Path(model) / "config.json").read_text())["train"]["per_layout"])
        except (OSError, ValueError, KeyError, TypeError):
            cache[model] = None
    return cache[model]


def trial_per_layout(trial: dict, cache: dict[str, int | None]) -> int | None:
    """The trajectories per layout the trial's checkpoint was trained on (0: all), from the trial
    record or the checkpoint's config.json (``cache``: model path -> value); None when unknown."""
    n = trial["per_layout"] if "per_layout" in trial else _checkpoint_per_layout(str(trial.get("model", "")), cache)
    return None if n is None else int(n)


def read_trials(path: Path) -> list[dict]:
    """The finished trials of a ``trials.jsonl`` (a torn last line is ignored)."""
    return read_jsonl(path)


def parse_summary(summary: dict[str, Any], source: str = "") -> dict[tuple[str, str, str], Cell]:
    """``<preset>.<task>.<method>.<objects>`` -> Cell, keyed ``(task, method, objects)``."""
    out = {}
    for key, v in summary.items():
        parts = key.split(".")
        if len(parts) < 4 or not isinstance(v, dict) or "mean" not in v:
            continue
        preset, task, method, objs = ".".join(parts[:-3]), parts[-3], parts[-2], parts[-1]
        out[(task, method, objs)] = Cell(float(v["mean"]), float(v.get("std", 0.0)), int(v.get("trials", 0)),
                                         int(v.get("seeds", 0)), preset, source, bool(v.get("pooled")))
    return out


def _merge(into: dict, new: dict) -> None:
    for k, c in new.items():
        if k not in into or c.trials >= into[k].trials:
            into[k] = c


def _newer(a: dict | None, b: dict) -> bool:
    """True when search-time result ``b`` should replace ``a`` (Ours over others, then the later)."""
    if a is None:
        return True
    rank = lambda d: (d.get("method") == "ours", str(d.get("written_at", "")))   # noqa: E731
    return rank(b) >= rank(a)


def _files(roots: Iterable[Path], name: str) -> list[Path]:
    out = []
    for r in roots:
        out += [r / name] if (r / name).is_file() else sorted(r.rglob(name))
    return out


def load_results(roots: Iterable[Path]) -> Results:
    """Read every results file under ``roots``; UserError for a missing path or no results at all."""
    roots = [Path(r) for r in roots]
    for r in roots:
        if not r.is_dir():
            raise UserError(f"results folder {r} does not exist; pass a folder written by `gentp eval --out DIR`")
    res = Results()
    for p in _files(roots, SUMMARY):
        summary = _read_json(p)
        if (p.parent / TRIALS).is_file():
            from ..plan.evaluate import current_trials, summarize     # a retrained model's old trials never count
            cache: dict[str, int | None] = {}             # trials of older gentp: read off the checkpoint
            trials = [dict(t, per_layout=trial_per_layout(t, cache), _folder=str(p.parent))
                      for t in current_trials(read_trials(p.parent / TRIALS))]
            summary = summarize([t for t in trials if not t["per_layout"]])
            res.trials += trials
        _merge(res.cells, parse_summary(summary, str(p.parent)))
        res.sources.append(p)
    for p in _files(roots, SEARCH_TIME):
        d = _read_json(p)
        if isinstance(d, dict) and isinstance(d.get("results"), dict) and _newer(res.search_time, d):
            res.search_time = dict(d, _source=str(p))
        res.sources.append(p)
    if not res.sources:
        raise UserError(f"no results under {', '.join(map(str, roots))}: expected {SUMMARY} "
                        f"(`gentp eval --out DIR`) or {SEARCH_TIME} (`gentp eval search-time --out DIR`)")
    return res
