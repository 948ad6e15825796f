"""``run_report_tables``, ``run_report_claims``, ``run_report_breakdown`` and ``run_report_figures``:
read results, write tables, the claims checked, the per-instance breakdown, figures."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import click

from ..errors import UserError
from ..paths import runs_dir
from ..provenance import atomic_write_text, ensure_dir
from .breakdown import LAYOUT, breakdown_tables, roles_of
from .claims import check_claims
from .claims_render import CLAIM_FORMATS, render_claims
from .commands import layout_commands, search_time_command
from .figures import layout_points, plot_layout, plot_search_time
from .paper_values import METHODS
from .protocol import settings_notes
from .render import FORMATS, render
from .results import load_results
from .tables import STEPS, all_tables

#: The sample sizes of the Fig. 6 commands suggested when none exist (trajectories per layout).
FIG6_PER_LAYOUT = (20, 40, 60, 80, 100)


@dataclass(frozen=True)
class ReportTablesConfig:
    """`gentp report tables`."""

    results: tuple[Path, ...] = ()
    """Results folders (or parents of them); default: runs/eval and runs/search_time."""
    fmt: str = "markdown"
    """markdown, latex or csv."""
    vs_paper: bool = False
    """Put the paper's value beside each cell."""
    out: Path | None = None
    """File to write (default: print)."""


@dataclass(frozen=True)
class ReportClaimsConfig:
    """`gentp report claims`."""

    results: tuple[Path, ...] = ()
    """Results folders (or parents of them); default: runs/eval."""
    fmt: str = "markdown"
    """markdown or json."""
    alpha: float = 0.05
    """Significance level of the paired sign test."""
    out: Path | None = None
    """File to write (default: print)."""


@dataclass(frozen=True)
class ReportBreakdownConfig:
    """`gentp report breakdown`."""

    results: tuple[Path, ...] = ()
    """Results folders (or parents of them); default: runs/eval."""
    by: str | None = None
    """A role (food, bowl, A ...) or ``layout``; None: every role and the layout."""
    fmt: str = "markdown"
    """markdown, latex or csv."""
    out: Path | None = None
    """File to write (default: print)."""


@dataclass(frozen=True)
class ReportFiguresConfig:
    """`gentp report figures`."""

    results: tuple[Path, ...] = ()
    """Results folders (or parents of them); default: runs/eval and runs/search_time."""
    out: Path | None = None
    """Folder for the PNG and SVG files (default: <runs>/report/figures)."""


def _roots(results: tuple[Path, ...]) -> tuple[Path, ...]:
    """``--results`` or, by default, where `gentp eval` and `gentp eval search-time` write (the
    ``runs`` folder of the repository and of the working directory)."""
    if results:
        return results
    found = {p.resolve() for base in (runs_dir(), Path("runs")) for p in (base / "eval", base / "search_time")
             if p.is_dir()}
    if not found:
        raise UserError(f"no results folder given and none at {runs_dir()}/eval or {runs_dir()}/search_time; "
                        "pass --results DIR (written by `gentp eval --out DIR`)")
    return tuple(sorted(found))


def _emit(text: str, out: Path | None, example: str) -> None:
    """Print ``text``, or write it atomically to ``out`` (a file; ``example``: a name to suggest)."""
    if out is None:
        click.echo(text, nl=False)
        return
    if Path(out).is_dir():
        raise UserError(f"--out {out} is a folder; give a file name, e.g. {Path(out) / example}")
    atomic_write_text(Path(out), text)
    click.echo(f"wrote {out}")


def run_report_tables(cfg: ReportTablesConfig) -> str:
    """Tables I-IV from the results on disk, printed or written to ``cfg.out``; returns the text."""
    if cfg.fmt not in FORMATS:
        raise UserError(f"unknown format '{cfg.fmt}'; valid: {', '.join(FORMATS)}")
    text = render(all_tables(load_results(_roots(cfg.results)), cfg.vs_paper), cfg.fmt)
    _emit(text, cfg.out, "tables.md")
    return text


def run_report_claims(cfg: ReportClaimsConfig) -> str:
    """The paper's claims checked on the trials on disk (paired sign tests), printed or written to
    ``cfg.out``; returns the text."""
    if cfg.fmt not in CLAIM_FORMATS:
        raise UserError(f"unknown format '{cfg.fmt}'; valid: {', '.join(CLAIM_FORMATS)}")
    if not 0.0 < cfg.alpha < 1.0:
        raise UserError(f"--alpha must lie strictly between 0 and 1 (got {cfg.alpha:g})")
    roots = _roots(cfg.results)
    res = load_results(roots)
    if not res.trials:
        raise UserError(f"no trials under {', '.join(map(str, roots))}: the claims pair episodes, "
                        "so they need the trials.jsonl that `gentp eval --out DIR` writes")
    text = render_claims(check_claims(res.trials, cfg.alpha), cfg.fmt, settings_notes(res.trials))
    _emit(text, cfg.out, "claims.md" if cfg.fmt == "markdown" else "claims.json")
    return text


def run_report_breakdown(cfg: ReportBreakdownConfig) -> str:
    """Success split by each role's instance (and by layout) from the trials on disk, printed or
    written to ``cfg.out``; returns the text."""
    if cfg.fmt not in FORMATS:
        raise UserError(f"unknown format '{cfg.fmt}'; valid: {', '.join(FORMATS)}")
    roots = _roots(cfg.results)
    trials = load_results(roots).trials
    if not trials:
        raise UserError(f"no trials under {', '.join(map(str, roots))}: the breakdown counts trials, "
                        "so it needs the trials.jsonl that `gentp eval --out DIR` writes")
    if cfg.by is not None:
        valid = sorted({r for task in {str(t.get("task")) for t in trials} for r in roles_of(trials, task)})
        if cfg.by not in (*valid, LAYOUT):
            raise UserError(f"unknown --by '{cfg.by}'; valid: {', '.join(valid + [LAYOUT])}")
    tables, derived = breakdown_tables(trials, cfg.by)
    if not tables:
        raise UserError("these trials record neither their instances nor their layout (and their object "
                        "sets do not name a library set); rerun them with this revision's `gentp eval`")
    text = render(tables, cfg.fmt)
    _emit(text, cfg.out, "breakdown.md")
    if derived:
        click.echo(f"note: {derived} episode(s) ran before instances were recorded; their instances were drawn "
                   "again from the episode seed and the object library", err=True)
    return text


def run_report_figures(cfg: ReportFiguresConfig) -> list[Path]:
    """Fig. 6 and the search-time plot where their results exist; a skip line naming the command
    that would produce them otherwise. Returns the files written."""
    res = load_results(_roots(cfg.results))
    out = ensure_dir(Path(cfg.out or runs_dir() / "report" / "figures"))
    written: list[Path] = []
    points = layout_points(res.trials)
    if len({n for p in points.values() for n in p}) >= 2:
        written += plot_layout(points, out)
    else:
        click.echo("skipped Fig. 6: needs Cooking results (seen objects) from checkpoints trained with at least "
                   "two --per-layout sizes; e.g. " + layout_commands(METHODS[-1:], FIG6_PER_LAYOUT[:1])[0]
                   + f" (repeat per method and --per-layout in {','.join(map(str, FIG6_PER_LAYOUT))})")
    if res.search_time is not None:
        written += plot_search_time(res.search_time, out)
    else:
        click.echo("skipped the search-time plot: no search_time.json; run "
                   + search_time_command(("pruned", "bounded", "pixelwise"), STEPS))
    for p in written:
        click.echo(f"wrote {p}")
    return written
