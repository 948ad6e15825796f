"""Does a model tell a place on the microwave's roof from one into its cavity?

For a transition checkpoint, every successful place on a fixture with a roof over its cavity
(:func:`gentp_cli.sim.fixtures.roof`: the microwave) in the exploration data it was trained on, split
by where the clicked point is (on the roof, or lower: into the cavity). For each, the truth after
the step (``Inside(held, fixture)``), the encoder's reading of the next frame (f_syb(f_enc(o'))) and
the model's 1-step prediction (f_syb(f_trans(f_enc(o), skill, pixel)))). A representation pretrained
on scenes that never had an object on the roof read 25 of 41 roof places of the small Rearrangement
data as Inside, and the model predicted Inside for 40 of them (thirty-ninth session), so Cleaning's
plans put the towel on the roof.

    python benchmarks/roof_place_diag.py CKPT [--label NAME]

Records ``diag.roof_place.<task>.<label>.{roof,cavity}.{places,true_inside,read_inside,pred_inside}``
(fractions of the successful places; label: ``<method>-s<seed>`` unless given).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.results import record  # noqa: E402
from benchmarks.transition_diag import load_checkpoint  # noqa: E402
from gentp_cli.data.schema import SKILLS  # noqa: E402
from gentp_cli.sim.fixtures import fixture_geometry, roof  # noqa: E402
from gentp_cli.symbols import BINARY, UNARY  # noqa: E402
from gentp_cli.train.frames import open_checked  # noqa: E402
from gentp_cli.train.transition import _param  # noqa: E402

INSIDE, IN_HAND, PLACE = BINARY.index("Inside"), UNARY.index("InHand"), SKILLS.index("place")
ROOF_TOL = 0.01          # m below the roof's top face a clicked point still counts as on the roof


def roof_heights(names: list[str]) -> dict[int, float]:
    """Slot -> height of the roof's top face, for the fixtures among ``names`` that have one."""
    out = {}
    for k, n in enumerate(names):
        try:
            face = roof(fixture_geometry(n))
        except (KeyError, ValueError):
            continue
        if face is not None:
            out[k] = face[1][2]
    return out


@torch.no_grad()
def place_outcomes(model, trajs, names_of: list[list[str]]) -> dict[str, np.ndarray]:
    """Every successful place on a roofed fixture -> (P, 3) bool rows (true, read, predicted
    Inside(held, fixture)) under the keys ``roof`` and ``cavity``."""
    rows: dict[str, list[tuple[bool, bool, bool]]] = {"roof": [], "cavity": []}
    model.eval()
    for i, names in enumerate(names_of):
        roofs = roof_heights(names)
        a0, T = int(trajs.action_start[i]), int(trajs.length[i])
        steps = [t for t in range(T) if int(trajs.skill[a0 + t]) == PLACE and int(trajs.target[a0 + t]) in roofs
                 and bool(trajs.success[a0 + t])]
        if not steps:
            continue
        frames, acts = trajs.window_batch(np.asarray([[i, 0]]), T, "cpu")
        for t in steps:
            held = torch.nonzero(frames[t]["unary"][0, :, IN_HAND] == 1).flatten()
            if len(held) != 1:
                continue
            h, f = int(held[0]), int(trajs.target[a0 + t])
            args = (acts["skill"][:, t], acts["target"][:, t], _param(model, acts, t))
            _, pred = model.decode_symbols(model.transition(model.encode(frames[t]), *args, frames[t]["valid"]))
            _, read = model.decode_symbols(model.encode(frames[t + 1]))
            where = "roof" if float(trajs.point[a0 + t][2]) >= roofs[f] - ROOF_TOL else "cavity"
            rows[where].append((bool(frames[t + 1]["binary"][0, h, f, INSIDE] == 1),
                                bool(read[0, h, f, INSIDE] > 0), bool(pred[0, h, f, INSIDE] > 0)))
    return {k: np.asarray(v, dtype=bool).reshape(-1, 3) for k, v in rows.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("model", type=Path, help="a gentp train transition output folder")
    ap.add_argument("--label", default=None, help="name of the record (default <method>-s<seed>)")
    a = ap.parse_args()
    torch.set_num_threads(1)
    cfg, model, trajs = load_checkpoint(a.model)
    ds = open_checked(Path(cfg["data"]["root"]), "explore")
    per_layout = cfg["train"].get("per_layout", 0) or None
    names = [list(tr["states"][0]["names"]) for tr in ds.trajectories(per_layout=per_layout)]
    out = place_outcomes(model, trajs, names)
    label = a.label or f"{cfg['method']}-s{cfg['train']['seed']}"
    cmd = f"python benchmarks/roof_place_diag.py {a.model}" + (f" --label {a.label}" if a.label else "")
    for where, r in out.items():
        key = f"diag.roof_place.{cfg['task']}.{label}.{where}"
        print(f"{where}: {len(r)} successful places; Inside true {r[:, 0].sum()}, read {r[:, 1].sum()}, "
              f"predicted {r[:, 2].sum()}")
        record(f"{key}.places", int(len(r)), "count", cmd, "successful places on (roof) or into (cavity) the fixture")
        for j, name in enumerate(("true_inside", "read_inside", "pred_inside")):
            if len(r):
                record(f"{key}.{name}", round(float(r[:, j].mean()), 3), "fraction", cmd)


if __name__ == "__main__":
    main()
