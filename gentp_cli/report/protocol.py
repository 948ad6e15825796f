"""How a report's trials searched, in words: which of gentp's settings beyond the paper were on.

Every `gentp eval` trial records its search settings (plan/evaluate.py ``SETTINGS``). A table or a
claim built from trials of several settings compares more than methods, so the reports say which
settings their trials ran with -- one line when all agree, one per setting with its trial count
when they do not.
"""

from __future__ import annotations

from collections import Counter
from typing import Any, Iterable

#: (sampler setting or None for a search setting, key, the paper's value, label when it differs).
BEYOND_PAPER: tuple[tuple[str | None, str, Any, str], ...] = (
    (None, "merge", False, "merged states"),
    ("sampler", "pixel_choice", "confidence", "central pixels"),
    ("sampler", "observed_masks", False, "observed masks (Ours)"),
    ("sampler", "static_fixtures", False, "static fixtures"),
    ("sampler", "invariants", False, "invariants"),
    ("sampler", "preconditions", False, "preconditions"),
    ("sampler", "frame", False, "frame axioms"),
    ("sampler", "effects", False, "--effects"),
    ("sampler", "target_frame", False, "--target-frame"),
    ("sampler", "target_pairs", False, "--target-pairs"),
    ("sampler", "held_pairs", False, "--held-pairs"),
    ("sampler", "hand_state", False, "--hand-state"),
    ("sampler", "hand_full", False, "--hand-full"),
    ("sampler", "occlusion", False, "--occlusion"),
    ("sampler", "pixelwise", False, "pixel-wise"),
    (None, "partial", False, "--partial"),
    (None, "reground", False, "--reground"),
    (None, "replan", False, "--replan"),
)


def describe(trial: dict) -> str:
    """One trial's search settings -> ``"time limit 60 s; beyond the paper: merged states, ..."``
    (``"settings not recorded"`` for a trial from before they were)."""
    from ..plan.evaluate import recorded_settings     # torch: imported when trials are read, as in load_results
    if not isinstance(trial.get("sampler"), dict):
        return "settings not recorded"
    trial = recorded_settings(trial)
    on = []
    for where, key, paper, label in BEYOND_PAPER:
        value = (trial["sampler"] if where else trial).get(key, paper)
        if value != paper:
            on.append(f"{value} pixels" if key == "pixel_choice" else label)
    for key, label in (("retries", "--retries"), ("beam", "--beam")):
        if trial.get(key):
            on.append(f"{label} {trial[key]}")
    limit = trial.get("time_limit")
    head = f"time limit {limit:g} s" if isinstance(limit, (int, float)) else "time limit not recorded"
    return f"{head}; beyond the paper: {', '.join(on) if on else 'none'}"


def settings_notes(trials: Iterable[dict]) -> list[str]:
    """The distinct settings of ``trials``, most trials first: ``["search (all 200 trials): ..."]``
    when they agree, ``["search (120 of 200 trials): ...", ...]`` when they do not; [] for none."""
    counts = Counter(describe(t) for t in trials)
    total = sum(counts.values())
    if len(counts) == 1:
        return [f"search (all {total} trials): {next(iter(counts))}"]
    return [f"search ({n} of {total} trials): {text}" for text, n in counts.most_common()]
