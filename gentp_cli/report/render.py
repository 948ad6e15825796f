"""Render :class:`~.tables.Table` s as Markdown, LaTeX or CSV text."""

from __future__ import annotations

import csv
import io

from .tables import Table

FORMATS = ("markdown", "latex", "csv")


def _md(t: Table) -> str:
    head = [t.corner, *t.columns]
    lines = [f"### Table {t.ident}: {t.title}", "", "| " + " | ".join(head) + " |",
             "|" + "|".join(["---"] + [":---:"] * len(t.columns)) + "|"]
    lines += ["| " + " | ".join([label, *cells]) + " |" for label, cells in t.rows]
    lines += [""] + [f"_{n}_" for n in t.notes]
    if t.commands:
        lines += ["", "Missing cells (—); to fill them:", "", "```sh", *t.commands, "```"]
    return "\n".join(lines) + "\n"


_TEX = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_",
        "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}",
        "±": r"$\pm$", "—": "---", ">": r"$>$", "<": r"$<$"}


def tex_escape(s: str) -> str:
    """Escape LaTeX specials (and write ± — > as math / dashes)."""
    return "".join(_TEX.get(ch, ch) for ch in s)


def _tex(t: Table) -> str:
    lines = [r"\begin{table}[]", r"\centering", f"\\caption{{{tex_escape(t.title)}}}",
             r"\begin{tabular}{l|" + "c" * len(t.columns) + "}", r"\toprule",
             " & ".join(map(tex_escape, [t.corner, *t.columns])) + r" \\ \hline"]
    lines += [" & ".join(map(tex_escape, [label, *cells])) + r" \\" for label, cells in t.rows]
    lines += [r"\bottomrule", r"\end{tabular}", f"\\label{{gentp:table-{t.ident}}}", r"\end{table}"]
    lines += [f"% {n}" for n in t.notes] + [f"% fill: {c}" for c in t.commands]
    return "\n".join(lines) + "\n"


def _csv(t: Table) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["table", t.corner, *t.columns])
    for label, cells in t.rows:
        w.writerow([t.ident, label, *cells])
    for c in t.commands:
        w.writerow([t.ident, "fill", c])
    return buf.getvalue()


def render(tables: list[Table], fmt: str) -> str:
    """All tables in one text, in format ``fmt`` (one of :data:`FORMATS`)."""
    one = {"markdown": _md, "latex": _tex, "csv": _csv}[fmt]
    parts = [one(t) for t in tables]
    return "".join(parts) if fmt == "csv" else "\n".join(parts)
