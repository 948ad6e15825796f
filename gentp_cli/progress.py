"""Progress bars that stay readable in a log file.

On a terminal a bar redraws at most once a second; written to anything else (a chain's log, CI)
at most once every :data:`LOG_INTERVAL_S` seconds, so an epoch of a few minutes is a few lines of
the log instead of one line per batch. Postfixes (the running loss) never force a redraw.
"""

from __future__ import annotations

import sys
from typing import Any

from tqdm import tqdm

#: Seconds between two redraws of a bar whose stream is not a terminal.
LOG_INTERVAL_S = 30.0


def is_terminal(stream: Any) -> bool:
    """Does ``stream`` write to a terminal?"""
    isatty = getattr(stream, "isatty", None)
    try:
        return bool(isatty and isatty())
    except ValueError:                     # a closed stream
        return False


def bar(iterable: Any = None, **kwargs: Any) -> tqdm:
    """``tqdm(iterable, **kwargs)`` on stderr (or ``file=``), its redraw interval chosen by whether
    the stream is a terminal (see the module docstring); an explicit ``mininterval`` wins."""
    stream = kwargs.pop("file", None) or sys.stderr
    tty = is_terminal(stream)
    kwargs.setdefault("mininterval", 1.0 if tty else LOG_INTERVAL_S)
    if not tty:
        kwargs["dynamic_ncols"] = False
    return tqdm(iterable, file=stream, **kwargs)
