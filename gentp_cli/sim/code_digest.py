"""A checksum of the simulator's code: what an executed skill's outcome depends on besides the task spec.

Eval trials record it (``sim_sha256``) so that trials executed by an older version of the skills or
the kitchen (another approach route, other physics settings) are not taken for this one's
(plan/evaluate.py: current_trials). It covers every module of ``gentp_cli/sim``, so an edit of any of
them -- a docstring too -- makes earlier trials stale: rerunning them is cheaper than deciding which
edits could change an outcome.
"""

from __future__ import annotations

import hashlib
from functools import lru_cache
from pathlib import Path

SIM_DIR = Path(__file__).resolve().parent


@lru_cache(maxsize=1)
def sim_digest() -> str:
    """sha256 over the names and bytes of the simulator package's modules, in name order."""
    h = hashlib.sha256()
    for path in sorted(SIM_DIR.glob("*.py")):
        h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()
