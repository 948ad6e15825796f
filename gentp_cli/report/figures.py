"""Fig. 6 (Cooking success vs training data per layout) and the search-time plot, with
matplotlib's Agg backend, each as PNG and SVG.

Fig. 6's x axis is the trajectories per layout a checkpoint was trained on (``--per-layout``;
0 = all, drawn last as "all"), read from the trial record or the checkpoint's ``config.json``
(:func:`~.results.trial_per_layout`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from ..provenance import atomic_write_bytes
from .paper_values import METHOD_LABELS, METHODS, SEARCH_TIME, SEARCH_TIME_LIMIT
from .results import trial_per_layout
from .tables import SEARCH_ROWS, STEPS

FIG6_TASK, FIG6_OBJECTS = "cooking", "seen"


def layout_points(trials: list[dict]) -> dict[str, dict[int, tuple[float, float, int]]]:
    """method -> per_layout -> (mean, std over training seeds, trials) for Cooking, seen objects."""
    groups: dict[tuple[str, int], dict[Any, list[bool]]] = {}
    cache: dict[str, int | None] = {}
    for t in trials:
        if t.get("task") != FIG6_TASK or t.get("objects") != FIG6_OBJECTS:
            continue
        n = trial_per_layout(t, cache)
        if n is not None:
            groups.setdefault((t["method"], int(n)), {}).setdefault(t.get("train_seed", 0), []).append(t["success"])
    out: dict[str, dict[int, tuple[float, float, int]]] = {}
    for (m, n), seeds in groups.items():
        rates = [sum(v) / len(v) for v in seeds.values()]
        mean = sum(rates) / len(rates)
        std = math.sqrt(sum((r - mean) ** 2 for r in rates) / len(rates))
        out.setdefault(m, {})[n] = (mean, std, sum(len(v) for v in seeds.values()))
    return out


def _over(e: dict) -> bool:
    return bool(e.get("over_limit")) or e.get("mean_s") is None


def _order(n: int) -> float:
    return math.inf if n == 0 else n


def _save(fig, out: Path, stem: str) -> list[Path]:
    import io
    paths = []
    for ext in ("png", "svg"):
        buf = io.BytesIO()
        fig.savefig(buf, format=ext, dpi=150, bbox_inches="tight")
        atomic_write_bytes(out / f"{stem}.{ext}", buf.getvalue())
        paths.append(out / f"{stem}.{ext}")
    return paths


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_layout(points: dict, out: Path) -> list[Path]:
    """Fig. 6: one line per method, success (± std) vs trajectories per layout."""
    plt = _pyplot()
    xs = sorted({n for p in points.values() for n in p}, key=_order)
    fig, ax = plt.subplots(figsize=(5, 3.5))
    for m in [m for m in METHODS if m in points] + [m for m in points if m not in METHODS]:
        ns = [n for n in xs if n in points[m]]
        ax.errorbar([xs.index(n) for n in ns], [points[m][n][0] for n in ns], yerr=[points[m][n][1] for n in ns],
                    marker="o", capsize=3, label=METHOD_LABELS.get(m, m))
    ax.set_xticks(range(len(xs)), ["all" if n == 0 else str(n) for n in xs])
    ax.set_xlabel("training trajectories per layout")
    ax.set_ylabel("success rate")
    ax.set_ylim(0, 1)
    ax.set_title("Cooking, 3 layouts (seen objects)")
    ax.legend(fontsize=8)
    paths = _save(fig, out, "fig6_layouts")
    plt.close(fig)
    return paths


def plot_search_time(st: dict[str, Any], out: Path) -> list[Path]:
    """Search seconds vs plan steps, log scale; hit-the-limit points drawn at the limit as open
    markers; the paper's Table IV dashed."""
    plt = _pyplot()
    limit = float(st.get("time_limit", SEARCH_TIME_LIMIT))
    fig, ax = plt.subplots(figsize=(5, 3.5))
    for i, (variant, label) in enumerate(SEARCH_ROWS):
        data, color = st.get("results", {}).get(variant, {}), f"C{i}"
        entries = [(k, data.get(str(k), data.get(k))) for k in STEPS]
        ok = [(k, e) for k, e in entries if e and not _over(e)]
        over = [k for k, e in entries if e and _over(e)]
        if ok:
            ax.errorbar([k for k, _ in ok], [max(e["mean_s"], 1e-3) for _, e in ok],
                        yerr=[e.get("ci95_s") or 0 for _, e in ok], marker="o", capsize=3, color=color, label=label)
        if over:
            ax.scatter(over, [limit] * len(over), marker="^", facecolors="none", edgecolors=color,
                       label=f"{label} >{limit:g} s")
        paper = [(k, v[0] if v else SEARCH_TIME_LIMIT) for k, v in SEARCH_TIME.get(variant, {}).items()]
        if paper:                                               # beyond-the-paper variants have no paper line
            ax.plot([k for k, _ in paper], [y for _, y in paper], ls="--", lw=1, color=color, alpha=0.5,
                    label=f"{label} (paper)")
    ax.set_yscale("log")
    ax.set_xticks(STEPS)
    ax.set_xlabel("plan steps")
    ax.set_ylabel("search time (s)")
    ax.set_title("Search time: pruned (Ours) vs pixel-wise")
    ax.legend(fontsize=7)
    paths = _save(fig, out, "search_time")
    plt.close(fig)
    return paths
