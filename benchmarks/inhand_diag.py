"""After a pick: does the transition model predict InHand(target), and does the encoder see it?

For a transition checkpoint, over its exploration data's pick actions on a target not yet held:
the share of successful picks after which the model's predicted next state has InHand(target)
(``pred_after_ok``), of failed picks after which it wrongly does (``pred_after_fail``), and of
successful picks whose true next frame the frozen encoder decodes as InHand(target)
(``encoder_after_ok``: the held object is mostly hidden under the hand at the home pose).
Records ``diag.inhand_after_pick.<task>.<method>[-held-tilt<T>].<name>`` (validation trajectories).

    python benchmarks/inhand_diag.py CKPT [CKPT ...]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.results import record  # noqa: E402
from gentp_cli.data.schema import SKILLS  # noqa: E402
from benchmarks.transition_diag import load_checkpoint  # noqa: E402
from gentp_cli.symbols import UNARY  # noqa: E402
from gentp_cli.train.checkpoint import held_tilt_of  # noqa: E402
from gentp_cli.train.frames import encode_states  # noqa: E402

IN_HAND = UNARY.index("InHand")


@torch.no_grad()
def inhand_rates(model, trajs, ids) -> dict[str, float]:
    """The three shares of the module docstring over trajectories ``ids``."""
    X = encode_states(model.encode, trajs.states, "cpu")
    counts = {"ok": [0, 0, 0], "fail": [0, 0]}                # [n, predicted, encoder]
    for i in ids:
        s0, a0 = int(trajs.state_start[i]), int(trajs.action_start[i])
        for t in range(int(trajs.length[i])):
            a, s = a0 + t, s0 + t
            tg = int(trajs.target[a])
            before = trajs.states.batch(torch.tensor([s]), "cpu")["unary"][0, tg, IN_HAND].item()
            if int(trajs.skill[a]) != SKILLS.index("pick") or before != 0:
                continue
            param = trajs.pixel[a:a + 1] if model.param_kind == "pixel" else trajs.point[a:a + 1]
            nxt = model.transition(X[s][None], trajs.skill[a:a + 1], trajs.target[a:a + 1], param)
            pred = bool(model.decode_symbols(nxt)[0][0, tg, IN_HAND] > 0)
            c = counts["ok" if bool(trajs.success[a]) else "fail"]
            c[0], c[1] = c[0] + 1, c[1] + pred
            if bool(trajs.success[a]):
                c[2] += bool(model.decode_symbols(X[s + 1][None])[0][0, tg, IN_HAND] > 0)
    ok, fail = counts["ok"], counts["fail"]
    return {"pred_after_ok": ok[1] / max(1, ok[0]), "pred_after_fail": fail[1] / max(1, fail[0]),
            "encoder_after_ok": ok[2] / max(1, ok[0]), "n_ok": ok[0], "n_fail": fail[0]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("models", type=Path, nargs="+")
    a = ap.parse_args()
    torch.set_num_threads(1)
    for ck in a.models:
        cfg, model, trajs = load_checkpoint(ck)
        r = inhand_rates(model.eval(), trajs, cfg["val_trajectories"])
        tilt = held_tilt_of(cfg)                      # data rendered with gen-data --held-tilt: a key of its own
        key = f"diag.inhand_after_pick.{cfg['task']}.{cfg['method']}" + (f"-held-tilt{tilt:g}" if tilt else "")
        cmd = f"python benchmarks/inhand_diag.py {ck}"
        note = (f"{r['n_ok']} successful / {r['n_fail']} failed picks of a free target (validation); "
                f"syb_weight {cfg['train'].get('syb_weight')}, change_weight {cfg['train'].get('change_weight', 0.0)}")
        for name in ("pred_after_ok", "pred_after_fail", "encoder_after_ok"):
            record(f"{key}.{name}", round(r[name], 4), "fraction", cmd, note)
        print(f"{cfg['method']} {cfg['task']}: {r}")


if __name__ == "__main__":
    main()
