"""The paper's four claims (Sec. IV-B), checked on the trials on disk: ``gentp report claims``.

A claim is a list of comparisons "method A beats method B on task T, object sets O". The trials
of A and B on the same episode (task, object set, episode seed and training seed: `gentp eval`
runs the same episodes for every method) are paired, and the exact two-sided sign test on the
pairs that one method succeeds in and the other fails says how likely so uneven a split is when
neither is better. A comparison, and a claim over all its comparisons' pairs pooled, is

* ``holds``: A wins more of the split pairs than B, with p < alpha;
* ``contradicted``: B wins more of them, with p < alpha;
* ``not shown``: neither (too few episodes, or no real difference);
* ``not measured``: no episode ran with both (the command that would run it is listed).

A claim's headline is the pooled verdict with a tally of its comparisons' own (pooling gains
power, but can hide a comparison that does not hold: the paper claims each).

Comparisons use the checkpoints trained on all the data (``--per-layout 0``), except the fourth
claim's, which compare the methods at each training-data size of Fig. 6 (Cooking, Seen).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

from .commands import fill_commands
from .paper_values import MEAN_UNSEEN, METHOD_LABELS, METHODS, ROW_LABELS, UNSEEN, paper_success
from .results import trial_per_layout
from .stats import sign_test

HOLDS, CONTRADICTED, NOT_SHOWN, NOT_MEASURED = "holds", "contradicted", "not shown", "not measured"
VERDICTS = (HOLDS, CONTRADICTED, NOT_SHOWN, NOT_MEASURED)
SEEN = ("seen",)
#: The chain that trains and evaluates Fig. 6's points (the small preset's Cooking data: 300 per layout).
FIG6_COMMAND = "gentp experiment reproduce --preset small --tasks cooking --fig6 100,200"


@dataclass(frozen=True)
class Spec:
    """``better`` beats ``worse`` on ``task`` over the object sets ``objects``, with checkpoints
    trained on ``per_layout`` trajectories per layout (0: all)."""

    better: str
    worse: str
    task: str
    objects: tuple[str, ...]
    per_layout: int = 0

    def label(self) -> str:
        objs = "Unseen 1-3" if self.objects == UNSEEN else ", ".join(ROW_LABELS[o] for o in self.objects)
        size = f", {self.per_layout} per layout" if self.per_layout else ""
        return f"{self.task.capitalize()}, {objs}{size}"

    def paper(self) -> tuple[float, float] | None:
        """The paper's success of (better, worse) on these cells (Unseen 1-3: its mean unseen row)."""
        if self.per_layout:
            return None
        row = MEAN_UNSEEN if self.objects == UNSEEN else self.objects[0] if len(self.objects) == 1 else None
        a, b = (paper_success(self.task, row, m) if row else None for m in (self.better, self.worse))
        return None if a is None or b is None else (a, b)


@dataclass(frozen=True)
class Comparison:
    """The paired episodes of one :class:`Spec`: successes of each side and the split pairs."""

    spec: Spec
    pairs: int
    better_ok: int
    worse_ok: int
    better_only: int
    worse_only: int

    @property
    def p(self) -> float:
        return sign_test(self.better_only, self.worse_only)

    def verdict(self, alpha: float) -> str:
        return verdict(self.pairs, self.better_only, self.worse_only, alpha)


@dataclass
class ClaimResult:
    """One claim: its comparisons, the pooled verdict, notes and the commands that fill its gaps."""

    key: str
    title: str
    paper: str
    comparisons: list[Comparison]
    alpha: float
    notes: list[str] = field(default_factory=list)
    commands: list[str] = field(default_factory=list)

    def pooled(self) -> tuple[int, int, int]:
        """(pairs, better only, worse only) over every comparison."""
        return (sum(c.pairs for c in self.comparisons), sum(c.better_only for c in self.comparisons),
                sum(c.worse_only for c in self.comparisons))

    def p(self) -> float:
        """The sign test over the pooled split pairs."""
        _, a, b = self.pooled()
        return sign_test(a, b)

    def verdict(self) -> str:
        return verdict(*self.pooled(), self.alpha)

    def tally(self) -> dict[str, int]:
        """How many of the comparisons, each on its own, got each verdict (in the order of VERDICTS)."""
        got = [c.verdict(self.alpha) for c in self.comparisons]
        return {v: got.count(v) for v in VERDICTS if v in got}

    def headline(self) -> str:
        """The pooled verdict and the comparisons' own: "holds (pooled; comparisons: 1 holds, 1 not shown)"."""
        if not self.comparisons:
            return NOT_MEASURED
        return f"{self.verdict()} (pooled; comparisons: {', '.join(f'{n} {v}' for v, n in self.tally().items())})"


def verdict(pairs: int, better_only: int, worse_only: int, alpha: float) -> str:
    """holds / contradicted / not shown / not measured (see the module docstring)."""
    if pairs == 0:
        return NOT_MEASURED
    if sign_test(better_only, worse_only) < alpha:
        return HOLDS if better_only > worse_only else CONTRADICTED
    return NOT_SHOWN


def episode_outcomes(trials: list[dict]) -> dict[tuple, bool]:
    """(method, task, objects, per_layout, episode, training seed) -> success. Where one key has
    several trials (the same method and seed evaluated into two folders) the last read counts."""
    cache: dict[str, int | None] = {}
    out = {}
    for t in trials:
        n = trial_per_layout(t, cache) or 0
        out[(t["method"], t["task"], t["objects"], n, t["episode"], t.get("train_seed", 0))] = bool(t["success"])
    return out


def compare(outcomes: dict[tuple, bool], spec: Spec) -> Comparison:
    """Pair the episodes both methods of ``spec`` ran and count who succeeded."""
    def side(method: str) -> dict[tuple, bool]:
        return {k[2:]: v for k, v in outcomes.items()
                if k[0] == method and k[1] == spec.task and k[2] in spec.objects and k[3] == spec.per_layout}
    a, b = side(spec.better), side(spec.worse)
    keys = sorted(set(a) & set(b))
    return Comparison(spec, len(keys), sum(a[k] for k in keys), sum(b[k] for k in keys),
                      sum(a[k] and not b[k] for k in keys), sum(b[k] and not a[k] for k in keys))


def _missing_cells(outcomes: dict[tuple, bool], specs: list[Spec]) -> list[tuple[str, str, str]]:
    """(task, method, objects) cells a full-data comparison lacks, for :func:`fill_commands`."""
    have = {(k[1], k[0], k[2]) for k in outcomes if k[3] == 0}
    cells = [(s.task, m, o) for s in specs if not s.per_layout for m in (s.better, s.worse) for o in s.objects]
    return list(dict.fromkeys(c for c in cells if c not in have))


def _rate(outcomes: dict[tuple, bool], method: str, task: str, objects: tuple[str, ...]) -> tuple[int, int]:
    vals = [v for k, v in outcomes.items() if k[0] == method and k[1] == task and k[2] in objects and k[3] == 0]
    return sum(vals), len(vals)


def drop_notes(outcomes: dict[tuple, bool]) -> list[str]:
    """Rearrangement, Seen -> Unseen 1-3, for each method with and without pretraining (the paper:
    w.o. pre from > 0.6 to about 0; Ours and DAF drop 0.2 and 0.3)."""
    notes = []
    for m in ("ours", "ours-no-pre", "daf", "daf-no-pre"):
        (s, ns), (u, nu) = _rate(outcomes, m, "rearrangement", SEEN), _rate(outcomes, m, "rearrangement", UNSEEN)
        if ns and nu:
            notes.append(f"{METHOD_LABELS[m]}: Seen {s / ns:.2f} ({ns}) -> Unseen {u / nu:.2f} ({nu}); paper "
                         f"{paper_success('rearrangement', 'seen', m):.2f} -> "
                         f"{paper_success('rearrangement', MEAN_UNSEEN, m):.2f}")
    return notes


def hybrid_specs(outcomes: dict[tuple, bool]) -> list[Spec]:
    return [Spec("ours", "ours-no-seg", t, o) for t in ("rearrangement", "cooking") for o in (SEEN, UNSEEN)] + \
        [Spec("ours", "ours-no-seg", "cleaning", SEEN)]


def grounding_specs(outcomes: dict[tuple, bool]) -> list[Spec]:
    return [Spec("ours", "daf", t, SEEN) for t in ("cleaning", "cooking")]


def pretraining_specs(outcomes: dict[tuple, bool]) -> list[Spec]:
    return [Spec("ours", "ours-no-pre", "rearrangement", UNSEEN), Spec("daf", "daf-no-pre", "rearrangement", UNSEEN)]


def sample_specs(outcomes: dict[tuple, bool]) -> list[Spec]:
    """Ours against each other method at every training-data size (Cooking, Seen) both ran, the
    full data included; none unless Ours ran at two sizes or more."""
    sizes = sorted({k[3] for k in outcomes if k[0] == "ours" and k[1] == "cooking" and k[2] == "seen"})
    if len(sizes) < 2:
        return []
    return [Spec("ours", m, "cooking", SEEN, n) for n in sizes for m in METHODS if m != "ours"
            if any(k[0] == m and k[1] == "cooking" and k[2] == "seen" and k[3] == n for k in outcomes)]


#: key -> (title, the paper's words, the comparisons given the outcomes on disk).
CLAIMS: dict[str, tuple[str, str, Callable[[dict], list[Spec]]]] = {
    "hybrid": ("The hybrid representation beats w.o. seg",
               "In all three experiments, the model learned without low-level segmentation details (Ours w.o. seg) "
               "underperforms Ours in both Seen and Unseen object settings.", hybrid_specs),
    "grounding": ("Spatial grounding beats DAF on Cleaning and Cooking",
                  "Our approach with the spatially-grounded transition model outperforms DAF for more than 15% "
                  "with Seen objects in these two environments.", grounding_specs),
    "pretraining": ("Pretraining keeps Unseen success; w.o. pre collapses",
                    "Both models trained without the pre-trained representation suffer a huge performance drop "
                    "from >60% success rate down to close to 0% [Seen to Unseen, Rearrangement]; both models "
                    "with it have a smaller drop.", pretraining_specs),
    "sample": ("Pretraining improves sample efficiency",
               "Our approach with the pre-trained representation outperforms the baseline methods in all three "
               "training settings with different amounts of training samples [Fig. 6, Cooking].", sample_specs),
}


def check_claims(trials: list[dict], alpha: float = 0.05) -> list[ClaimResult]:
    """Every claim of :data:`CLAIMS` on ``trials`` (current `gentp eval` trial records)."""
    outcomes = episode_outcomes(trials)
    out = []
    for key, (title, paper, specs_of) in CLAIMS.items():
        specs = specs_of(outcomes)
        res = ClaimResult(key, title, paper, [compare(outcomes, s) for s in specs], alpha)
        res.commands = fill_commands(_missing_cells(outcomes, specs))
        if key == "pretraining":
            res.notes = drop_notes(outcomes)
        if key == "sample" and not specs:
            res.notes = ["needs Cooking (Seen) trials of Ours and another method from checkpoints trained with "
                         "at least two --per-layout sizes"]
            res.commands = [FIG6_COMMAND]
        out.append(res)
    return out
