"""Render :class:`~.claims.ClaimResult` s as Markdown or JSON."""

from __future__ import annotations

import json
from typing import Any, Sequence

from .claims import ClaimResult, Comparison
from .paper_values import METHOD_LABELS

CLAIM_FORMATS = ("markdown", "json")


def _name(method: str) -> str:
    return METHOD_LABELS.get(method, method)


def _row(c: Comparison, alpha: float) -> str:
    s = c.spec
    rate = (lambda k: f"{k / c.pairs:.2f}") if c.pairs else (lambda k: "—")   # noqa: E731
    paper = s.paper()
    cells = [f"{_name(s.better)} vs {_name(s.worse)}, {s.label()}", str(c.pairs), rate(c.better_ok),
             rate(c.worse_ok), str(c.better_only), str(c.worse_only), f"{c.p:.3f}" if c.pairs else "—",
             "—" if paper is None else f"{paper[0]:.2f} vs {paper[1]:.2f}", c.verdict(alpha)]
    return "| " + " | ".join(cells) + " |"


def _claim_md(i: int, r: ClaimResult, level: int) -> list[str]:
    pairs, a_only, b_only = r.pooled()
    lines = [f"{'#' * level} {i}. {r.title}: {r.headline()}", "", f"> {r.paper}", ""]
    if r.comparisons and pairs:
        first = r.comparisons[0].spec
        same = all(c.spec.better == first.better and c.spec.worse == first.worse for c in r.comparisons)
        a, b = (_name(first.better), _name(first.worse)) if same else ("the side the paper favours", "the other side")
        lines += [f"All comparisons pooled: {pairs} paired episodes; {a} alone succeeds in {a_only}, {b} alone "
                  f"in {b_only}; p = {r.p():.3f}.", ""]
    if r.comparisons:
        lines += ["| Comparison (A vs B) | Episodes | A | B | A only | B only | p | Paper (A vs B) | Verdict |",
                  "|---|:---:|:---:|:---:|:---:|:---:|:---:|:---:|:---:|"]
        lines += [_row(c, r.alpha) for c in r.comparisons] + [""]
    lines += [f"- {n}" for n in r.notes] + ([""] if r.notes else [])
    if r.commands:
        lines += ["Not measured; to measure:", "", "```sh", *r.commands, "```", ""]
    return lines


def claims_markdown(results: list[ClaimResult], level: int = 2, search: Sequence[str] = ()) -> str:
    """The claims as one Markdown section headed at ``level`` (its claims one level below); ``search``:
    lines saying how the trials searched (:func:`gentp_cli.report.protocol.settings_notes`)."""
    alpha = results[0].alpha if results else 0.05
    lines = [f"{'#' * level} The paper's claims on these results", "",
             "Two methods are paired on the same episodes (task, object set, episode seed, training seed); the "
             "exact two-sided sign test runs on the episodes that one of them succeeds in and the other fails. "
             f"holds / contradicted: the split favours the claim / the other side with p < {alpha:g}; not shown: "
             "neither; not measured: no episode ran with both. A, B: success rates on the paired episodes.", ""]
    lines += [f"_{n}_" for n in search] + ([""] if search else [])
    for i, r in enumerate(results, 1):
        lines += _claim_md(i, r, level + 1)
    return "\n".join(lines).rstrip() + "\n"


def _comparison_dict(c: Comparison, alpha: float) -> dict[str, Any]:
    s = c.spec
    return {"better": s.better, "worse": s.worse, "task": s.task, "objects": list(s.objects),
            "per_layout": s.per_layout, "pairs": c.pairs, "better_successes": c.better_ok,
            "worse_successes": c.worse_ok, "better_only": c.better_only, "worse_only": c.worse_only,
            "p": c.p, "verdict": c.verdict(alpha), "paper": s.paper()}


def claims_json(results: list[ClaimResult]) -> str:
    """The claims as JSON: one object per claim with its verdict, pooled counts and comparisons."""
    out = []
    for r in results:
        pairs, a_only, b_only = r.pooled()
        out.append({"claim": r.key, "title": r.title, "paper": r.paper, "verdict": r.verdict(), "comparison_verdicts": r.tally(),
                    "alpha": r.alpha,
                    "pooled": {"pairs": pairs, "better_only": a_only, "worse_only": b_only},
                    "comparisons": [_comparison_dict(c, r.alpha) for c in r.comparisons],
                    "notes": r.notes, "commands": r.commands})
    return json.dumps(out, indent=2) + "\n"


def render_claims(results: list[ClaimResult], fmt: str, search: Sequence[str] = ()) -> str:
    """Markdown (with the ``search`` lines) or JSON (one of :data:`CLAIM_FORMATS`)."""
    return claims_markdown(results, search=search) if fmt == "markdown" else claims_json(results)
