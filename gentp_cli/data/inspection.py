"""``gentp data inspect PATH``: counts, the predicate balance table, failure reasons of
exploration data, and a few samples written as PNG (and optionally a rerun recording)."""

from __future__ import annotations

from collections import Counter
from itertools import islice
from pathlib import Path
from typing import Any, Iterator

import click
import numpy as np

from ..errors import UserError
from ..symbols import parse_goal
from .h5io import decode
from .labels import truth_from_dense
from .reader import Dataset, open_dataset
from .schema import BINARY, UNARY

PALETTE = np.array([[230, 25, 75], [60, 180, 75], [255, 225, 25], [0, 130, 200], [245, 130, 48], [145, 30, 180],
                    [70, 240, 240], [240, 50, 230], [210, 245, 60], [250, 190, 212], [0, 128, 128],
                    [220, 190, 255], [170, 110, 40], [128, 0, 0], [170, 255, 195], [128, 128, 0]], dtype=np.uint8)


def _label_blocks(ds: Dataset) -> Iterator[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(unary (..., N, U), binary (..., N, N, B), categories (..., N) str) per shard or trajectory;
    a fixture's category is its own name (sink, microwave, ...)."""
    for rec in ds.records():
        with ds.open(rec) as h5:
            groups = [h5] if ds.kind == "pretrain" else [h5[f"traj_{i}"] for i in range(rec["start"], rec["stop"])]
            for g in groups:
                shape = g["objects/categories"].shape
                cats = np.array(decode(g["objects/categories"][()].reshape(-1)), dtype=object)
                names = np.array(decode(g["objects/names"][()].reshape(-1)), dtype=object)
                cats = np.where(cats == "fixture", names, cats).astype(str).reshape(shape)
                u, b = g["labels/unary"][()], g["labels/binary"][()]
                if cats.ndim == 1:                      # explore: one name table per trajectory
                    cats = np.broadcast_to(cats, u.shape[:-1])
                yield u, b, cats


def balance(ds: Dataset, by_category: bool = False) -> dict[str, list[int]]:
    """Predicate (or ``Pred(cat_x, cat_y)``) -> [positives, negatives] over every stored atom."""
    out: dict[str, list[int]] = {}

    def add(key: str, pos: int, neg: int) -> None:
        acc = out.setdefault(key, [0, 0])
        acc[0] += pos
        acc[1] += neg
    for u, b, cats in _label_blocks(ds):
        for i, p in enumerate(UNARY):
            if not by_category:
                add(p, int((u[..., i] == 1).sum()), int((u[..., i] == 0).sum()))
                continue
            for c in np.unique(cats[cats != ""]):
                sel = u[..., i][cats == c]
                add(f"{p}({c})", int((sel == 1).sum()), int((sel == 0).sum()))
        for i, p in enumerate(BINARY):
            if not by_category:
                add(p, int((b[..., i] == 1).sum()), int((b[..., i] == 0).sum()))
                continue
            cx, cy = np.broadcast_arrays(cats[..., :, None], cats[..., None, :])
            for key, n in Counter(zip(cx[b[..., i] == 1], cy[b[..., i] == 1])).items():
                add(f"{p}({key[0]},{key[1]})", n, 0)
            for key, n in Counter(zip(cx[b[..., i] == 0], cy[b[..., i] == 0])).items():
                add(f"{p}({key[0]},{key[1]})", 0, n)
    return out


def balance_table(table: dict[str, list[int]], only_positive: bool = False) -> str:
    """The balance as aligned text rows: predicate, positives, negatives, positive share."""
    rows = [(k, p, n) for k, (p, n) in table.items() if p or not only_positive]
    width = max([len("predicate")] + [len(k) for k, _, _ in rows])
    lines = [f"  {'predicate':<{width}}  {'positives':>10}  {'negatives':>10}  {'positive %':>10}"]
    for k, p, n in rows:
        share = 100.0 * p / (p + n) if p + n else 0.0
        lines.append(f"  {k:<{width}}  {p:>10d}  {n:>10d}  {share:>9.2f}%")
    return "\n".join(lines)


def _explore_summary(ds: Dataset) -> list[str]:
    c = ds.manifest.counts()
    lines = ["trajectories per layout: " + ", ".join(f"{k} {v}" for k, v in c.get("layouts", {}).items())]
    lines.append(f"steps: {sum(c.get('reasons', {}).values())} ({ds.config['steps']} per trajectory)")
    lines.append("skill outcomes (ok / failed): " + ", ".join(
        f"{s} {ok}/{bad}" for s, (ok, bad) in c.get("skills", {}).items()))
    lines.append("failure reasons:")
    fails = {r: n for r, n in c.get("reasons", {}).items() if r != "ok"}
    width = max([6] + [len(r) for r in fails])
    lines += [f"  {r:<{width}}  {n:>7d}" for r, n in sorted(fails.items(), key=lambda kv: -kv[1])]
    lines.append(f"  {'(ok)':<{width}}  {c.get('reasons', {}).get('ok', 0):>7d}")
    return lines


def _png(path: Path, s: dict[str, Any], pixel: tuple[int, int] | None = None) -> None:
    import imageio.v3 as iio
    rgb = s["rgb"].copy()
    if pixel is not None and pixel[0] >= 0:
        r, c = pixel
        rgb[max(r - 1, 0):r + 2, max(c - 1, 0):c + 2] = (255, 0, 255)
    objs = np.zeros_like(rgb)
    for i in reversed(range(len(s["names"]))):
        objs[s["masks"][i]] = PALETTE[i % len(PALETTE)]
    d = s["depth"]
    dv = np.where(d > 0, 255 * (1 - (d - d[d > 0].min()) / max(np.ptp(d[d > 0]), 1e-6)), 0) if (d > 0).any() else d
    depth = np.repeat(dv.astype(np.uint8)[..., None], 3, axis=2)
    img = np.concatenate([rgb, objs, depth], axis=1).repeat(2, 0).repeat(2, 1)
    iio.imwrite(path, img)
    legend = [f"{i}: {n} ({c}, {inst}) colour {tuple(int(v) for v in PALETTE[i % len(PALETTE)])}"
              for i, (n, c, inst) in enumerate(zip(s["names"], s["categories"], s["instances"]))]
    true = [k for k, v in truth_from_dense(s["unary"], s["binary"], s["names"]).items() if v]
    path.with_suffix(".txt").write_text("\n".join(legend + ["", "true atoms:"] + true) + "\n")


def write_samples(ds: Dataset, folder: Path, n: int) -> list[Path]:
    """``n`` samples as PNG (rgb | name masks | depth) with a .txt of names and true atoms."""
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    if ds.kind == "pretrain":
        for s in islice(ds.frames(ds.splits[0]), n):
            out.append(folder / f"frame_{s['split']}_{s['index']:06d}.png")
            _png(out[-1], s)
        return out
    for traj in islice(ds.trajectories(), max(1, (n + 2) // 3)):
        for t, s in enumerate(traj["states"][:3]):
            pix = tuple(int(v) for v in traj["pixels"][t]) if t < len(traj["skills"]) else None
            out.append(folder / f"traj_{traj['episode_id']:05d}_state_{t:02d}.png")
            _png(out[-1], s, pix)
    return out[:n]


def _task_names(ds: Dataset) -> list[str]:
    """The roles and fixtures of the task an exploration dataset was made for."""
    from ..sim.spec import load_spec
    return list(load_spec(ds.config["task"]).names)


def _task_oracle(ds: Dataset) -> list[tuple[str, str]]:
    """The oracle plan of the task an exploration dataset was made for, as (skill, target) steps."""
    from ..sim.spec import load_spec
    return [(st.skill, st.target) for st in load_spec(ds.config["task"]).oracle]


def run_inspect(path: Path, samples: int = 4, png: Path | None = None, rrd: Path | None = None,
                by_category: bool = False, goal: str | None = None, plan: str | None = None) -> dict[str, list[int]]:
    """Print the report of the dataset at ``path``; returns the per-predicate balance. With ``goal``
    (an exploration dataset only) also how many states satisfy each of its literals and all of them;
    with ``plan`` how often each prefix of the plan's steps follows one another in the data."""
    ds = open_dataset(path)
    names: list[str] = []
    parsed = steps = None
    for flag, value in (("--goal", goal), ("--plan", plan)):    # bad input fails before the long part
        if value is not None and ds.kind != "explore":
            raise UserError(f"{flag} needs an exploration dataset; {path} is a {ds.kind} dataset")
    if goal is not None or plan is not None:
        names = _task_names(ds)
    if goal is not None:
        parsed = parse_goal(goal, names)
    if plan is not None:
        from .plan_coverage import parse_plan
        steps = parse_plan(plan, names, _task_oracle(ds))
    man, c = ds.manifest, ds.manifest.counts()
    size = sum(r["bytes"] for r in man.records())
    click.echo(f"dataset: {ds.root}")
    click.echo(f"  kind {man.kind}, schema {man.schema_version}, preset {man.preset or '-'}, "
               f"seed {man.config['seed']}, "
               f"revision {man.revisions[-1] if man.revisions else '?'}, complete, all {c['shards']} shard "
               f"checksums ok, {size / 1e6:.1f} MB")
    click.echo("  config: " + " ".join(f"{k}={','.join(map(str, v)) if isinstance(v, list) else v}"
                                       for k, v in man.config.items()))
    unit = "frames" if ds.kind == "pretrain" else "trajectories"
    click.echo("  " + ", ".join(f"{s}: {n} {unit}" for s, n in c["items"].items()))
    if ds.kind == "pretrain":
        click.echo(f"  frames with an object in hand: {c.get('held', 0)}")
    else:
        click.echo("\n".join("  " + line for line in _explore_summary(ds)))
    table = balance(ds)
    click.echo("predicate balance (every unary atom of every name, every binary atom of every ordered pair):")
    click.echo(balance_table(table))
    if by_category:
        click.echo("by argument category (rows with positives):")
        click.echo(balance_table(dict(sorted(balance(ds, by_category=True).items())), only_positive=True))
    if goal is not None:
        from .goal_coverage import coverage_table, goal_coverage
        click.echo(coverage_table(*goal_coverage(ds.root, parsed, names)))
    if steps is not None:
        from .plan_coverage import plan_coverage, plan_coverage_table
        click.echo(plan_coverage_table(plan_coverage(ds.root, steps, names, parsed)))
    if samples > 0:
        folder = png or ds.root / "inspect"
        files = write_samples(ds, Path(folder), samples)
        click.echo(f"samples: {len(files)} PNG files in {folder}")
    if rrd is not None:
        from ..viz.data_preview import write_preview
        click.echo(f"recording: {write_preview(ds, rrd, max(samples, 1))} (open with: rerun {rrd})")
    return table
