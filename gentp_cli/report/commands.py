"""The ``gentp ...`` command that would fill a missing table cell or figure point.

Checkpoint paths are placeholders (``<...>``): the report cannot know where they were trained.
The paper trains each method with 3 seeds and runs 30 trials per seed.
"""

from __future__ import annotations

from typing import Iterable

from .paper_values import UNSEEN

#: Cleaning is planned with the model trained on the Rearrangement data (same environment).
TRAIN_TASK = {"cleaning": "rearrangement"}


def _models(task: str, method: str) -> str:
    data = TRAIN_TASK.get(task, task)
    return " ".join(f"--model <{data}-{method}-seed{s}>" for s in range(3))


def eval_command(task: str, method: str, objects: Iterable[str]) -> str:
    """``gentp eval`` for one (task, method) and the object sets it lacks."""
    objs = ",".join(objects)
    return (f"gentp eval --task {task} {_models(task, method)} --objects {objs} --trials 30 "
            f"--out runs/eval/{task}-{method}")


def fill_commands(missing: list[tuple[str, str, str]]) -> list[str]:
    """One ``gentp eval`` per (task, method) covering its missing object sets, in table order."""
    by: dict[tuple[str, str], list[str]] = {}
    for task, method, objs in missing:
        for o in (UNSEEN if objs == "mean-unseen" else (objs,)):
            lst = by.setdefault((task, method), [])
            if o not in lst:
                lst.append(o)
    order = ("seen", *UNSEEN)
    return [eval_command(t, m, sorted(o, key=order.index)) for (t, m), o in by.items()]


def search_time_command(variants: Iterable[str], steps: Iterable[int]) -> str:
    """``gentp eval search-time`` for the variants and plan lengths a table lacks."""
    return (f"gentp eval search-time --model <rearrangement-ours-seed0> --variants {','.join(variants)} "
            f"--steps {','.join(map(str, steps))} --rollouts 20 --out runs/search_time")


def layout_commands(methods: Iterable[str], per_layout: Iterable[int]) -> list[str]:
    """Train on N trajectories per layout (Cooking), then evaluate: the points of Fig. 6."""
    out = []
    for m in methods:
        for n in per_layout:
            ck = f"runs/transition/cooking-{m}-per{n}"
            out.append(f"gentp train transition --data <cooking-explore-data> --method {m} --preset paper --per-layout {n} "
                       f"--out {ck} && gentp eval --task cooking --model {ck} --objects seen "
                       f"--out runs/eval/cooking-{m}-per{n}")
    return out
