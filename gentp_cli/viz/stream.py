"""Opening an ``.rrd`` recording: the one place that creates rerun streams."""

from __future__ import annotations

from pathlib import Path

import rerun as rr


def open_rrd(path: Path, application: str, recording_id: str | None = None) -> rr.RecordingStream:
    """A stream saving to ``path`` (parent folders created; recording id = file stem by default)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream(application, recording_id=recording_id or path.stem)
    rec.save(str(path))
    return rec
