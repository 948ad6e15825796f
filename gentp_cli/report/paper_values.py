"""The paper's numbers (gentp-paper.tex, Tables I-IV), for ``gentp report tables --vs-paper``."""

from __future__ import annotations

#: The paper's column order: DAF w.o. pre, DAF, Ours w.o. seg, Ours w.o. pre, Ours.
METHODS = ("daf-no-pre", "daf", "ours-no-seg", "ours-no-pre", "ours")
METHOD_LABELS = {"daf-no-pre": "DAF w.o. pre", "daf": "DAF", "ours-no-seg": "Ours w.o. seg",
                 "ours-no-pre": "Ours w.o. pre", "ours": "Ours"}
UNSEEN = ("unseen1", "unseen2", "unseen3")
MEAN_UNSEEN = "mean-unseen"
ROW_LABELS = {"seen": "Seen", "unseen1": "Unseen 1", "unseen2": "Unseen 2", "unseen3": "Unseen 3",
              MEAN_UNSEEN: "Mean unseen", "explored": "Explored"}

#: task -> object row -> success rate per method (in :data:`METHODS` order).
SUCCESS = {
    "rearrangement": {
        "seen": (0.65, 0.71, 0.29, 0.68, 0.65),
        "unseen1": (0.01, 0.62, 0.31, 0.1, 0.47),
        "unseen2": (0.0, 0.34, 0.28, 0.02, 0.39),
        "unseen3": (0.01, 0.26, 0.33, 0.01, 0.56),
        MEAN_UNSEEN: (0.01, 0.41, 0.31, 0.04, 0.47),
    },
    "cleaning": {
        "seen": (0.16, 0.08, 0.14, 0.44, 0.37),
    },
    "cooking": {
        "seen": (0.09, 0.30, 0.24, 0.10, 0.48),
        "unseen1": (0.09, 0.34, 0.22, 0.04, 0.32),
        "unseen2": (0.04, 0.12, 0.13, 0.03, 0.30),
        "unseen3": (0.03, 0.12, 0.16, 0.03, 0.31),
        MEAN_UNSEEN: (0.06, 0.19, 0.17, 0.04, 0.31),
    },
}

#: Table IV: search-time variant -> plan steps -> (mean s, 95% CI s), or None for ">1000".
SEARCH_TIME_LIMIT = 1000.0
SEARCH_TIME = {
    "pixelwise": {1: (23.9, 6.0), 2: None, 3: None, 4: None, 5: None},
    "pruned": {1: (0.9, 0.1), 2: (2.6, 0.2), 3: (8.9, 0.8), 4: (21.2, 2.4), 5: (79.6, 6.1)},
}


def paper_success(task: str, row: str, method: str) -> float | None:
    """The paper's success rate for one cell, or None where the paper has none."""
    vals = SUCCESS.get(task, {}).get(row)
    return None if vals is None or method not in METHODS else vals[METHODS.index(method)]
