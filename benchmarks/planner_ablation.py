"""Planner and data-size ablation, read from `gentp eval` folders (nothing is rerun).

Every trial records its model, its search settings and the executed steps. This groups the
current trials (weights unchanged since) of each folder by (model, planner settings) and records,
per group ``<task>.<objects>.<method>-<label>``:
``ablation.planner.<task>.<objects>.<method>-<label>.{success,plan_found,timed_out,steps_ok,planning_s}`` where
``success`` is pooled over every trial (the mean over training seeds when each ran as many trials),
``success_std`` the standard deviation of the per-seed success over training seeds (with 2 or more),
``plan_found`` is the share of trials with a plan, ``steps_ok`` the share of executed skills that
succeeded, and ``planning_s`` the median search time. The label names the model's exploration
trajectories per layout (``mask-stats`` for a representation built with it, ``fullres`` for one
whose mask statistics are taken at full resolution (``--full-res-colour``), ``floor0.5`` for
exploration data with that ``floor_share``, ``thompson`` for data explored with that ``skill_choice``, ``targets-success`` for its ``target_choice``, ``e40`` for a model trained for 40 epochs where its preset
says otherwise, ``f4`` for DAF with 4 Fourier frequencies of its parameter, ``cw0`` for a changed-atom weight other than its preset's, ``hand0.35`` / ``held-containers``
for a representation pretrained on data with that pick chance / with bowls and pans picked too)
and the settings that differ from the defaults (``pred-masks``,
``no-snap``, ``conf-pixel``, ``free-fixtures``, ``no-invariants``, ``no-preconditions``, ``effects``, ``target-frame``, ``no-frame``, ``no-merge``, ``replan``, ``partial``, ``reground``, ``beam16`` ...), so the figures of one model under several planners sit side by side.

    python benchmarks/planner_ablation.py runs/exp300/eval-rearrangement [more eval folders]
"""

from __future__ import annotations

import argparse
import functools
import json
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.results import record  # noqa: E402
from gentp_cli.plan.evaluate import current_trials, read_trials  # noqa: E402


@functools.lru_cache(maxsize=None)
def _configs(model: str) -> tuple[dict, dict]:
    """(checkpoint config, config of the dataset it was trained on), each {} when unreadable."""
    try:
        cfg = json.loads((Path(model) / "config.json").read_text())
    except (OSError, ValueError):
        return {}, {}
    try:
        return cfg, json.loads((Path(cfg["data"]["root"]) / "manifest.json").read_text())["config"]
    except (OSError, KeyError, ValueError, TypeError):
        return cfg, {}


def trajectories_per_layout(model: str) -> str:
    """'60traj' from the manifest of the dataset a checkpoint was trained on ('?traj' if unknown)."""
    cfg, data = _configs(model)
    if "trajectories" not in data:
        return "?traj"
    per = int((cfg.get("train") or {}).get("per_layout") or 0)
    return f"{min(per, data['trajectories']) if per else data['trajectories']}traj"


def floor_share(model: str) -> float:
    """The ``floor_share`` of the exploration data a checkpoint was trained on (0 when unknown)."""
    return float(_configs(model)[1].get("floor_share", 0.0))


def target_choice(model: str) -> str:
    """The ``target_choice`` of the exploration data a checkpoint was trained on (uniform when unknown)."""
    return str(_configs(model)[1].get("target_choice", "uniform"))


def skill_choice(model: str) -> str:
    """The ``skill_choice`` of the exploration data a checkpoint was trained on (uniform when unknown)."""
    return str(_configs(model)[1].get("skill_choice", "uniform"))


def mask_stats(model: str) -> bool:
    """Was the checkpoint's representation built with ``--mask-stats``? (False when unknown.)"""
    return bool((_configs(model)[0].get("model") or {}).get("mask_stats", False))


def full_res_colour(model: str) -> bool:
    """Was the checkpoint's representation built with ``--full-res-colour``? (False when unknown.)"""
    return bool((_configs(model)[0].get("model") or {}).get("full_res_colour", False))


def pretraining_config(model: str) -> dict:
    """The config of the pretraining dataset behind a checkpoint's representation ({} when unknown)."""
    rep = (_configs(model)[0].get("representation") or {}).get("path")
    if not rep:
        return {}
    return _configs(rep)[1]


def pretraining_label(model: str) -> list[str]:
    """``["hand0.35", "held-containers"]`` when the representation's pretraining data picked with
    another chance than the first small preset's (0.15) or also picked bowls and pans, else ``[]``."""
    data = pretraining_config(model)
    out = []
    if data and float(data.get("p_in_hand", 0.15)) != 0.15:
        out.append(f"hand{float(data['p_in_hand']):g}")
    if {"bowl", "pan"} & set(data.get("pick_categories", ())):
        out.append("held-containers")
    return out


def epochs_label(model: str) -> list[str]:
    """``["e40"]`` when the checkpoint trained for other epochs than its preset's, else ``[]``."""
    from gentp_cli.train.config import TRANSITION_PRESETS
    cfg = _configs(model)[0]
    epochs, preset = (cfg.get("train") or {}).get("epochs"), TRANSITION_PRESETS.get(cfg.get("preset", ""))
    return [f"e{epochs}"] if epochs is not None and preset is not None and epochs != preset.epochs else []


def param_label(model: str) -> list[str]:
    """``["f4"]`` for a DAF checkpoint with 4 Fourier frequencies of its parameter, else ``[]``."""
    cfg = _configs(model)[0]
    freqs = int((cfg.get("train") or {}).get("param_freqs") or 0)
    return [f"f{freqs}"] if freqs and str(cfg.get("method", "")).startswith("daf") else []


def change_weight_label(model: str) -> list[str]:
    """``["cw0"]`` when the checkpoint trained with another changed-atom weight than its preset's, else ``[]``."""
    from gentp_cli.train.config import TRANSITION_PRESETS
    cfg = _configs(model)[0]
    weight, preset = (cfg.get("train") or {}).get("change_weight"), TRANSITION_PRESETS.get(cfg.get("preset", ""))
    return [f"cw{weight:g}"] if weight is not None and preset is not None and weight != preset.change_weight else []


def label(trial: dict) -> str:
    """The model's data size (``mask-stats``, epochs when not its preset's), then the search settings
    that are not gentp's defaults."""
    s = trial.get("sampler") or {}
    parts = [trajectories_per_layout(trial["model"])] + (["mask-stats"] if mask_stats(trial["model"]) else [])
    parts += ["fullres"] if full_res_colour(trial["model"]) else []
    parts += epochs_label(trial["model"]) + param_label(trial["model"]) + change_weight_label(trial["model"])
    parts += pretraining_label(trial["model"])
    if floor_share(trial["model"]) > 0:
        parts.append(f"floor{floor_share(trial['model']):g}")
    if skill_choice(trial["model"]) != "uniform":
        parts.append(skill_choice(trial["model"]))
    if target_choice(trial["model"]) != "uniform":
        parts.append(f"targets-{target_choice(trial['model'])}")
    if not s.get("observed_masks", False):
        parts.append("pred-masks")
    elif "snap" not in s:                          # trials from before objects snapped to their masks
        parts.append("no-snap")
    if s.get("pixel_choice", "confidence") != "central":
        parts.append("conf-pixel")
    if not s.get("static_fixtures", False):
        parts.append("free-fixtures")
    if not s.get("invariants", False):
        parts.append("no-invariants")
    if not s.get("preconditions", False):
        parts.append("no-preconditions")
    if s.get("effects", False):
        parts.append("effects")
    if s.get("target_frame", False):
        parts.append("target-frame")
    if not s.get("frame", False):
        parts.append("no-frame")
    if trial.get("beam"):
        parts.append(f"beam{trial['beam']}")
    if trial.get("merge") is False:
        parts.append("no-merge")
    if trial.get("replan"):
        parts.append("replan")
    if trial.get("partial"):
        parts.append("partial")
    if trial.get("reground"):
        parts.append("reground")
    return "-".join(parts)


def summarize(trials: list[dict]) -> dict[str, float]:
    steps = [e["success"] for t in trials for e in t.get("execution", [])]
    return {"success": sum(t["success"] for t in trials) / len(trials),
            "plan_found": sum(bool(t["found"]) for t in trials) / len(trials),
            "timed_out": sum(bool(t["timed_out"]) for t in trials) / len(trials),
            "steps_ok": sum(steps) / len(steps) if steps else 0.0,
            "planning_s": statistics.median(t["planning_s"] for t in trials), "trials": len(trials)}


def per_seed_std(trials: list[dict]) -> tuple[int, float]:
    """(training seeds, population std of their success rates) of one group."""
    by: dict[int, list[bool]] = {}
    for t in trials:
        by.setdefault(int(t.get("train_seed") or 0), []).append(bool(t["success"]))
    rates = [sum(v) / len(v) for v in by.values()]
    return len(rates), statistics.pstdev(rates) if len(rates) > 1 else 0.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("evals", type=Path, nargs="+", help="gentp eval results folders")
    ap.add_argument("--objects", default="seen", help="object set of the trials counted")
    a = ap.parse_args()
    groups: dict[tuple[str, str, str], list[dict]] = {}
    for folder in a.evals:
        for t in current_trials(read_trials(folder / "trials.jsonl")):
            if t["objects"] == a.objects:
                groups.setdefault((t["task"], t["method"], label(t)), []).append(t)
    cmd = "python benchmarks/planner_ablation.py " + " ".join(map(str, a.evals)) + \
        (f" --objects {a.objects}" if a.objects != "seen" else "")
    for (task, method, lab), trials in sorted(groups.items()):
        s = summarize(trials)
        seeds, std = per_seed_std(trials)
        models = sorted({t["model"] for t in trials})
        note = f"{method}, {s['trials']} {a.objects} trials, {seeds} training seed(s), model(s) {', '.join(models)}"
        print(f"{task} {method} {lab}: " + ", ".join(f"{k} {v:.2f}" for k, v in s.items()))
        for k in ("success", "plan_found", "timed_out", "steps_ok"):
            record(f"ablation.planner.{task}.{a.objects}.{method}-{lab}.{k}", round(s[k], 3), "fraction", cmd, note)
        if seeds > 1:
            record(f"ablation.planner.{task}.{a.objects}.{method}-{lab}.success_std", round(std, 3),
                   "fraction (std over training seeds)", cmd, note)
        record(f"ablation.planner.{task}.{a.objects}.{method}-{lab}.planning_s", round(s["planning_s"], 2),
               "s (median)", cmd, note)


if __name__ == "__main__":
    main()
