"""The ``gentp report`` commands (thin: build a config, call one run_*). They only read results
on disk (``gentp eval``, ``gentp eval search-time``) and never rerun anything.

Register on the main group with :func:`register`; ``python -m gentp_cli.cli_report ...`` runs
``gentp`` with them registered.
"""

from __future__ import annotations

from pathlib import Path

import click

_RESULTS = click.option("--results", "results", multiple=True, type=click.Path(path_type=Path),
                        help="Results folder or a parent of several (repeat; default: runs/eval and runs/search_time).")


@click.group("report")
def report() -> None:
    """The paper's tables and figures from the results on disk (never reruns anything)."""


@report.command("tables")
@_RESULTS
@click.option("--format", "fmt", type=click.Choice(["markdown", "latex", "csv"]), default="markdown",
              show_default=True, help="Output format.")
@click.option("--vs-paper", is_flag=True, help="Put the paper's value beside each cell.")
@click.option("--out", type=click.Path(path_type=Path), default=None, help="File to write (default: print).")
def tables(results, fmt, vs_paper, out) -> None:
    """Tables I-III (success: Rearrangement, Cleaning, Cooking) and IV (search time); a missing
    cell is '—', with the `gentp eval ...` command that would fill it below the table."""
    from .report.run import ReportTablesConfig, run_report_tables
    run_report_tables(ReportTablesConfig(tuple(results), fmt, vs_paper, out))


@report.command("claims")
@_RESULTS
@click.option("--format", "fmt", type=click.Choice(["markdown", "json"]), default="markdown",
              show_default=True, help="Output format.")
@click.option("--alpha", type=float, default=0.05, show_default=True,
              help="Significance level of the paired sign test (between 0 and 1).")
@click.option("--out", type=click.Path(path_type=Path), default=None, help="File to write (default: print).")
def claims(results, fmt, alpha, out) -> None:
    """The paper's four claims (hybrid beats w.o. seg; spatial grounding beats DAF on Cleaning and
    Cooking; pretraining keeps Unseen success; sample efficiency), each checked on the trials on
    disk: two methods paired on the same episodes, an exact sign test on the episodes they split,
    and a verdict (holds, contradicted, not shown, not measured) with the commands that fill gaps."""
    from .report.run import ReportClaimsConfig, run_report_claims
    run_report_claims(ReportClaimsConfig(tuple(results), fmt, alpha, out))


@report.command("breakdown")
@_RESULTS
@click.option("--by", default=None, metavar="ROLE|layout",
              help="Split by this role's instance (food, bowl, A, towel ...) or by layout "
                   "(default: one table per role, and one by layout).")
@click.option("--format", "fmt", type=click.Choice(["markdown", "latex", "csv"]), default="markdown",
              show_default=True, help="Output format.")
@click.option("--out", type=click.Path(path_type=Path), default=None, help="File to write (default: print).")
def breakdown(results, by, fmt, out) -> None:
    """Success by object instance and by layout: per task, one table per role, rows (object set,
    instance), one column per method, cells 'successes/trials (plans found)', every training seed
    pooled. Shows which instances a cell's failures fall on."""
    from .report.run import ReportBreakdownConfig, run_report_breakdown
    run_report_breakdown(ReportBreakdownConfig(tuple(results), by, fmt, out))


@report.command("figures")
@_RESULTS
@click.option("--out", type=click.Path(path_type=Path), default=None,
              help="Folder for the PNG and SVG files (default: <runs>/report/figures).")
def figures(results, out) -> None:
    """Fig. 6 (Cooking success vs training data per layout) and the search-time plot (log scale)."""
    from .report.run import ReportFiguresConfig, run_report_figures
    run_report_figures(ReportFiguresConfig(tuple(results), out))


def register(main: click.Group) -> None:
    """Add ``report`` to the ``gentp`` group (idempotent)."""
    main.add_command(report)


if __name__ == "__main__":   # pragma: no cover - until cli.py registers it
    from .cli import main as _main
    from .cli import run as _run
    register(_main)
    _run()
