"""``gentp report breakdown``: success split by the object instance of each role, or by layout.

A table cell of Tables I-III pools every episode of an object set; which instances (or layouts)
its failures fall on is where a researcher looks next (the forty-fifth session: Cooking Ours'
Unseen 2 failures were nearly all one egg, never predicted Cooked in the pan). Each trial records
its instances and layout (``gentp eval`` since the forty-fifth session); for older trials of a
named object set the instances are drawn again the way the episode drew them
(:func:`~gentp_cli.sim.instances.choose_instances` with the episode seed), and their layout is
unknown.
"""

from __future__ import annotations

from collections import defaultdict
from typing import Iterable

import numpy as np

from ..errors import UserError
from .paper_values import METHOD_LABELS, METHODS
from .tables import SUCCESS_TABLES, Table

LAYOUT = "layout"
UNKNOWN = "not recorded"


def method_label(trial: dict) -> str:
    """The column a trial counts in: its method, with ``per N`` for a Fig. 6 subset model."""
    m = str(trial.get("method", "?"))
    label = METHOD_LABELS.get(m, m)
    per = int(trial.get("per_layout", 0) or 0)
    return f"{label} (per {per})" if per else label


#: Column rank of each method label: the paper's column order.
_RANKS = {METHOD_LABELS[m]: i for i, m in enumerate(METHODS)}


def _method_order(label: str) -> tuple[int, str]:
    return _RANKS.get(label.split(" (per ")[0], len(_RANKS)), label


class InstanceDeriver:
    """The instances of trials recorded without them: the episode's draw from its object set,
    repeated (no simulator; the object library must be the one the trials ran with)."""

    def __init__(self) -> None:
        self._library = None
        self._roles: dict[str, dict[str, str]] = {}
        self._drawn: dict[tuple, dict[str, str] | None] = {}

    def __call__(self, trial: dict) -> dict[str, str] | None:
        recorded = trial.get("instances")
        if isinstance(recorded, dict):
            return {str(k): str(v) for k, v in recorded.items()}
        objs, task = trial.get("objects"), trial.get("task")
        if not isinstance(objs, str) or objs == "explored" or not task or "episode" not in trial:
            return None
        key = (task, objs, int(trial["episode"]))
        if key not in self._drawn:
            try:
                self._drawn[key] = self._draw(task, objs, key[2])
            except UserError:                  # no library here, or a set or task it does not have
                self._drawn[key] = None
        return self._drawn[key]

    @property
    def derived(self) -> int:
        """How many distinct (task, object set, episode) draws were repeated."""
        return sum(v is not None for v in self._drawn.values())

    def _draw(self, task: str, objs: str, episode: int) -> dict[str, str]:
        from ..sim.instances import choose_instances
        if self._library is None:
            from ..objects.manifest import load_library
            self._library = load_library()
        if task not in self._roles:
            from ..sim.spec import load_spec
            self._roles[task] = dict(load_spec(task).roles)
        chosen = choose_instances(self._roles[task], self._library, objs, np.random.default_rng(episode))
        return {role: inst.name for role, inst in chosen.items()}


def group_key(trial: dict, by: str, derive: InstanceDeriver) -> str:
    """The row value of ``trial`` when split ``by`` a role or :data:`LAYOUT`."""
    if by == LAYOUT:
        return str(trial.get("layout") or UNKNOWN)
    inst = derive(trial)
    return UNKNOWN if inst is None else inst.get(by, UNKNOWN)


def roles_of(trials: Iterable[dict], task: str) -> list[str]:
    """The task's roles in its spec's order (those of recorded trials if the spec is not here)."""
    from ..sim.spec import load_spec
    try:
        return list(load_spec(task).roles)
    except UserError:
        seen: dict[str, None] = {}
        for t in trials:
            seen.update(dict.fromkeys(t.get("instances") or {}))
        return list(seen)


def breakdown_tables(trials: list[dict], by: str | None = None) -> tuple[list[Table], int]:
    """One table per (task, role) -- or per task when ``by`` is a role name or ``layout`` -- with
    rows (object set, instance or layout) and one column per method: ``successes/trials (plans)``.
    Returns the tables and how many episodes had their instances drawn again."""
    derive = InstanceDeriver()
    by_task: dict[str, list[dict]] = defaultdict(list)
    for t in trials:
        by_task[str(t.get("task", "?"))].append(t)
    idents = {task: ident for ident, task, *_ in SUCCESS_TABLES}      # Tables I-III's numbers
    tables = []
    for task in sorted(by_task, key=lambda k: (idents.get(k, "~"), k)):
        ts = by_task[task]
        splits = [by] if by else [*roles_of(ts, task), LAYOUT]
        for split in splits:
            table = _table(ts, task, split, derive, idents.get(task, task))
            if table is not None:
                tables.append(table)
    return tables, derive.derived


def _table(trials: list[dict], task: str, split: str, derive: InstanceDeriver, ident: str) -> Table | None:
    """The table of one task split by ``split``; None when no trial says anything about it."""
    counts: dict[tuple[str, str], dict[str, list[int]]] = defaultdict(lambda: defaultdict(lambda: [0, 0, 0]))
    for t in trials:
        key = group_key(t, split, derive)
        c = counts[(str(t.get("objects", "?")), key)][method_label(t)]
        c[0] += bool(t.get("success"))
        c[1] += 1
        c[2] += bool(t.get("found"))
    if all(k == UNKNOWN for _, k in counts):
        return None
    columns = sorted({m for per in counts.values() for m in per}, key=_method_order)
    rows = []
    for objs, key in sorted(counts, key=lambda ok: (ok[0], ok[1])):
        cells = counts[(objs, key)]
        rows.append((f"{objs} · {key}", [f"{c[0]}/{c[1]} ({c[2]})" if (c := cells.get(m)) else "—"
                                         for m in columns]))
    what = "layout" if split == LAYOUT else f"{split} instance"
    return Table(f"{ident}.{split}", f"{task.capitalize()}, success by {what}", f"Objects · {what}", columns, rows,
                 notes=["successes/trials of every training seed pooled; (n): trials whose first search found a plan"])
