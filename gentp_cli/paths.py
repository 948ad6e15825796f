"""Where things live: the repository root, built assets, task specs and run folders."""

from __future__ import annotations

import os
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent


def assets_dir() -> Path:
    """The object library folder (``GENTP_ASSETS`` overrides ``<repo>/assets``)."""
    return Path(os.environ.get("GENTP_ASSETS", REPO_ROOT / "assets"))


def tasks_dir() -> Path:
    """The folder of task spec files (``GENTP_TASKS`` overrides ``<repo>/tasks``)."""
    return Path(os.environ.get("GENTP_TASKS", REPO_ROOT / "tasks"))


def runs_dir() -> Path:
    """Default parent folder of run outputs (``GENTP_RUNS`` overrides ``<repo>/runs``)."""
    return Path(os.environ.get("GENTP_RUNS", REPO_ROOT / "runs"))
