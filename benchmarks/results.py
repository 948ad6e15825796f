"""Read and update ``benchmarks/results.json`` and regenerate ``benchmarks/RESULTS.md``.

Each entry is ``{"value", "unit", "command", "revision", "measured_at"}`` (plus optional
``machine`` and ``note``), keyed by a dotted name such as ``oracle.cooking-l1.seen.success``.
"""

from __future__ import annotations

import json
import platform
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from gentp_cli.provenance import atomic_write_text, git_revision, now_iso  # noqa: E402

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results.json"
RESULTS_MD = HERE / "RESULTS.md"


def machine() -> str:
    import os
    return f"{platform.system()} {platform.machine()}, {os.cpu_count()} cores, python {platform.python_version()}"


def load() -> dict:
    return json.loads(RESULTS.read_text()) if RESULTS.exists() else {}


def record(key: str, value, unit: str, command: str, note: str | None = None, revision: str | None = None,
           measured_at: str | None = None) -> None:
    """Set one entry and rewrite both files (``revision``/``measured_at``: those of the run the figure comes
    from, when it is recorded from saved results; default: now, at this checkout's revision)."""
    data = load()
    entry = {"value": value, "unit": unit, "command": command, "revision": revision or git_revision(),
             "measured_at": measured_at or now_iso(), "machine": machine()}
    if note:
        entry["note"] = note
    data[key] = entry
    atomic_write_text(RESULTS, json.dumps(data, indent=2, sort_keys=True) + "\n")
    write_markdown(data)


def forget(keys: list[str]) -> None:
    """Drop entries (figures an over-limit run no longer has) and rewrite both files."""
    data = load()
    if any(k in data for k in keys):
        for k in keys:
            data.pop(k, None)
        atomic_write_text(RESULTS, json.dumps(data, indent=2, sort_keys=True) + "\n")
        write_markdown(data)


def write_markdown(data: dict) -> None:
    lines = ["# Benchmark results", "",
             "Latest figure of every benchmark (generated from `results.json` by `benchmarks/results.py`; "
             "rerun with `make bench`).", "",
             "| key | value | unit | revision | measured | command |", "|---|---|---|---|---|---|"]
    for key in sorted(data):
        e = data[key]
        v = e["value"]
        v = f"{v:.4g}" if isinstance(v, float) else str(v)
        lines.append(f"| `{key}` | {v} | {e['unit']} | {e['revision']} | {e['measured_at'][:10]} | `{e['command']}` |")
    notes = [f"- `{k}`: {data[k]['note']}" for k in sorted(data) if data[k].get("note")]
    if notes:
        lines += ["", "## Notes", ""] + notes
    machines = sorted({e.get("machine", "?") for e in data.values()})
    lines += ["", "Machines: " + "; ".join(machines), ""]
    first = ["RESULTS.extra.md", "RESULTS.reproduce.md"]   # then the labelled tables of success_bench.py
    for name in first + sorted(p.name for p in HERE.glob("RESULTS.*.md") if p.name not in first):
        if (HERE / name).exists():
            lines += [(HERE / name).read_text()]
    atomic_write_text(RESULTS_MD, "\n".join(lines))
