"""rerun recording of one `gentp plan`: the search tree, the root's skill-effect map coloured by
predicted symbolic state, the confidence map (Fig. 4 of the paper) and the executed episode.

Entity paths: ``world/camera/rgb`` (the observation planned on), ``plan/tree`` (nodes as 2D
points: x = depth, y = order within the depth; goal nodes red; edges as line strips),
``plan/table`` (the plan as text), ``plan/effect/<skill>/<target>`` (an RGB image: every
evaluated pixel coloured by the id of its predicted symbolic state), ``plan/confidence/<skill>/<target>``
(the confidence of each evaluated pixel), ``episode/rgb`` and ``episode/log`` on the ``step`` timeline.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr

from .stream import open_rrd

_PALETTE = np.array([[230, 25, 75], [60, 180, 75], [255, 225, 25], [0, 130, 200], [245, 130, 48], [145, 30, 180],
                     [70, 240, 240], [240, 50, 230], [210, 245, 60], [250, 190, 212], [0, 128, 128],
                     [220, 190, 255]], dtype=np.uint8)


def _tree(rec, tree: list[dict]) -> None:
    if not tree:
        return
    slot, pos = {}, {0: (0.0, 0.0)}
    for n in tree:
        k = slot.get(n["depth"], 0)
        slot[n["depth"]] = k + 1
        pos[n["id"]] = (float(n["depth"]), float(k))
    pts = np.array([pos[n["id"]] for n in tree] + [pos[0]])
    colors = [[230, 25, 75] if n["goal"] else [120, 120, 120] for n in tree] + [[0, 130, 200]]
    labels = [f"{n['skill']} {n['target']} {n['confidence']:.2f}" for n in tree] + ["root"]
    rec.log("plan/tree/nodes", rr.Points2D(pts, colors=colors, labels=labels, radii=0.1), static=True)
    rec.log("plan/tree/edges", rr.LineStrips2D([[pos[n["parent"]], pos[n["id"]]] for n in tree if n["parent"] in pos],
                                               colors=[[180, 180, 180]]), static=True)


def _maps(rec, maps: dict | None, names) -> None:
    if not maps:
        return
    groups, pixels, keys, conf = maps["groups"], maps["pixels"], maps["keys"], maps["confidence"]
    ids = {k: i for i, k in enumerate(dict.fromkeys(keys))}
    for g in np.unique(groups):
        s, t = divmod(int(g), maps["n"])
        rows = np.nonzero(groups == g)[0]
        eff = np.zeros((128, 128, 3), np.uint8)
        cmap = np.zeros((128, 128), np.float32)
        for i in rows:
            r, c = pixels[i]
            eff[max(r - 1, 0):r + 2, max(c - 1, 0):c + 2] = _PALETTE[ids[keys[i]] % len(_PALETTE)]
            cmap[max(r - 1, 0):r + 2, max(c - 1, 0):c + 2] = conf[i]
        path = f"{maps['skills'][s]}/{names[t]}"
        rec.log(f"plan/effect/{path}", rr.Image(eff), static=True)
        rec.log(f"plan/confidence/{path}", rr.DepthImage(cmap, meter=1.0), static=True)


def log_plan(path: Path, frame, names, result, sampler, rows: list[dict], episode: list) -> None:
    """Write ``path`` (.rrd) for one search ``result`` (with its tree) and the executed ``episode``
    ((rgb, SkillResult) per step)."""
    path = Path(path)
    rec = open_rrd(path, "gentp-plan")
    rec.log("world/camera/rgb", rr.Image(frame.rgb), static=True)
    _tree(rec, result.tree)
    _maps(rec, getattr(sampler, "maps", None), names)
    table = "\n".join(f"{r['step']}. {r['skill']} {r['target']} at {tuple(r['pixel'])} conf {r['confidence']:.3f}"
                      for r in rows) or "no plan"
    rec.log("plan/table", rr.TextDocument(table), static=True)
    for i, (rgb, res) in enumerate(episode):
        rec.set_time("step", sequence=i)
        rec.log("episode/rgb", rr.Image(rgb))
        rec.log("episode/log", rr.TextLog(f"{res.skill} at {res.pixel}: {'ok' if res.success else res.reason}"))
    rec.flush() if hasattr(rec, "flush") else None
