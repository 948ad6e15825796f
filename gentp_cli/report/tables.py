"""Tables I-IV as plain data (:class:`Table`): titles, the paper's rows and columns, cell text,
and the commands that would fill the missing cells. Rendering lives in :mod:`.render`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .commands import fill_commands, search_time_command
from .paper_values import (MEAN_UNSEEN, METHOD_LABELS, METHODS, ROW_LABELS, SEARCH_TIME, SEARCH_TIME_LIMIT,
                           UNSEEN, paper_success)
from .protocol import settings_notes
from .results import Cell, Results

MISSING = "—"
POOLED = "*"

#: (table id, task, title, corner label, object rows), in the paper's order.
SUCCESS_TABLES = (
    ("I", "rearrangement", "Results of the Rearrangement task", "Switching",
     ("seen", *UNSEEN, MEAN_UNSEEN)),
    ("II", "cleaning", "Results of the Cleaning task", "Cleaning", ("seen",)),
    ("III", "cooking", "Results of the Cooking task", "Cooking", ("seen", *UNSEEN, MEAN_UNSEEN)),
)
SEARCH_ROWS = (("pixelwise", "Pixel-wise"), ("pruned", "Ours"), ("bounded", "Ours + merge + bound + narrowing (gentp)"),
               ("planned", "gentp + effects + target pairs (as the presets plan)"))
STEPS = (1, 2, 3, 4, 5)


@dataclass
class Table:
    """One table: ``rows`` are (label, cell texts in ``columns`` order); ``commands`` fill its gaps."""

    ident: str
    title: str
    corner: str
    columns: list[str]
    rows: list[tuple[str, list[str]]]
    commands: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


def mean_unseen(cells: dict, task: str, method: str) -> Cell | None:
    """Mean of the three unseen cells (std: root mean square of theirs); None unless all three exist."""
    cs = [cells.get((task, method, o)) for o in UNSEEN]
    if any(c is None for c in cs):
        return None
    return Cell(sum(c.mean for c in cs) / 3, math.sqrt(sum(c.std ** 2 for c in cs) / 3),
                sum(c.trials for c in cs), min(c.seeds for c in cs), pooled=any(c.pooled for c in cs))


def beyond_rows(res: Results, task: str, rows: tuple[str, ...]) -> tuple[str, ...]:
    """The object sets ``task`` was evaluated on besides the table's ``rows`` (e.g. ``explored``), by name."""
    return tuple(sorted({o for (t, _, o) in res.cells if t == task} - set(rows)))


def success_text(cell: Cell | None, paper: float | None, vs_paper: bool) -> str:
    """``mean ± std (n)``, ``—`` when missing; with ``vs_paper`` `` [paper 0.47]`` after it."""
    text = MISSING if cell is None else f"{cell.mean:.2f} ± {cell.std:.2f} ({cell.trials}){POOLED * cell.pooled}"
    if vs_paper:
        text += f" [paper {'—' if paper is None else f'{paper:.2f}'}]"
    return text


def success_table(res: Results, ident: str, task: str, title: str, corner: str, rows: tuple[str, ...],
                  vs_paper: bool = False) -> Table:
    """Table I, II or III: object-set rows x the paper's five method columns."""
    out_rows, missing, pooled = [], [], False
    for r in rows:
        texts = []
        for m in METHODS:
            cell = mean_unseen(res.cells, task, m) if r == MEAN_UNSEEN else res.cells.get((task, m, r))
            if cell is None:
                missing.append((task, m, r))
            pooled |= cell is not None and cell.pooled
            texts.append(success_text(cell, paper_success(task, r, m), vs_paper))
        out_rows.append((ROW_LABELS[r], texts))
    for r in beyond_rows(res, task, rows):
        out_rows.append((f"{ROW_LABELS.get(r, r)} (beyond the paper)",
                         [success_text(res.cells.get((task, m, r)), None, vs_paper) for m in METHODS]))
    notes = ["cell: success rate, mean ± std over training seeds (trials)"]
    if any(r == MEAN_UNSEEN for r in rows):
        notes.append("Mean unseen: mean of Unseen 1-3 (std: root mean square of theirs)")
    notes += settings_notes(t for t in res.trials if t.get("task") == task and not t.get("per_layout"))
    if pooled:
        notes.append(f"{POOLED}: a training seed pools the trials of several model folders (same method and seed, "
                     "other data or settings); eval them into separate folders to compare")
    return Table(ident, title, corner, [METHOD_LABELS[m] for m in METHODS], out_rows, fill_commands(missing), notes)


def time_text(entry: dict | None, limit: float) -> str:
    """``mean ± ci``; ``>limit`` when the search hit the time limit; ``—`` when not run."""
    if entry is None:
        return MISSING
    if entry.get("over_limit") or entry.get("mean_s") is None:
        return f">{limit:g}"
    return f"{entry['mean_s']:.1f} ± {entry.get('ci95_s') or 0.0:.1f}"


def _paper_time(variant: str, k: int) -> str:
    if variant not in SEARCH_TIME:
        return "—"                                # beyond the paper
    v = SEARCH_TIME[variant].get(k)
    return f">{SEARCH_TIME_LIMIT:g}" if v is None else f"{v[0]:.1f} ± {v[1]:.1f}"


def search_time_table(res: Results, vs_paper: bool = False) -> Table:
    """Table IV: pixel-wise vs Ours (pruned) search seconds per plan length, mean ± 95% CI."""
    st = res.search_time or {}
    data, limit = st.get("results", {}), float(st.get("time_limit", SEARCH_TIME_LIMIT))
    rows, lacking = [], {}
    for variant, label in SEARCH_ROWS:
        texts = []
        for k in STEPS:
            entry = data.get(variant, {}).get(str(k), data.get(variant, {}).get(k))
            if entry is None:
                lacking.setdefault(variant, []).append(k)
            text = time_text(entry, limit)
            texts.append(text + (f" [paper {_paper_time(variant, k)}]" if vs_paper else ""))
        rows.append((label, texts))
    steps = sorted({k for ks in lacking.values() for k in ks})
    cmds = [search_time_command(list(lacking), steps)] if lacking else []
    notes = ["cell: search seconds, mean ± 95% CI over rollouts; >limit: the search hit the time limit"]
    if st.get("_source"):
        notes.append(f"from {st['_source']} (method {st.get('method', '?')}, {st.get('rollouts', '?')} rollouts)")
    return Table("IV", "Searching time cost (seconds)", "Plan steps", [str(k) for k in STEPS], rows, cmds, notes)


def all_tables(res: Results, vs_paper: bool = False) -> list[Table]:
    """Tables I-IV in the paper's order."""
    return [success_table(res, *spec, vs_paper=vs_paper) for spec in SUCCESS_TABLES] + \
        [search_time_table(res, vs_paper)]
