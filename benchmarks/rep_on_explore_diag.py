"""How well a representation reads the real frames of an exploration dataset.

The representation is pretrained on static scenes and frozen; the planner decodes real frames
with it at the root (and after every step with ``--replan``), and the skill preconditions read
the hand from it. For every ``--every``-th trajectory each stored state is encoded and decoded,
and accuracy and F1 per predicate are computed against the ground-truth labels, with the recall
of true atoms split by whether their objects are visible (a held object hides under the hand).
For the unary predicates it also separates ranking from calibration on the visible objects: the
AUC of the logit (true vs false atoms) and the false-positive rate at the heads' 0.5 threshold
(raw food read Cooked: a representation can rank well and still read most raw food as cooked).

Give a transition checkpoint (its frozen representation and its exploration data), or a
representation checkpoint with ``--data``. Records
``diag.rep_on_explore.<task>.<label>.f1.<predicate>``, ``.positives.<predicate>`` and, for the
unary ones, ``.auc_visible.<predicate>`` and ``.fpr_visible.<predicate>``, where the
label is the transition method or the representation folder's name (or ``--label``).

    python benchmarks/rep_on_explore_diag.py runs/exp200/train/rearrangement-ts-ours-s0
    python benchmarks/rep_on_explore_diag.py runs/exp200/train/rep-v2-hybrid-s0 --data runs/exp200/data/explore-cooking-ts
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.results import record  # noqa: E402
from benchmarks.transition_diag import load_checkpoint  # noqa: E402
from gentp_cli.symbols import BINARY, UNARY  # noqa: E402
from gentp_cli.train.frames import load_trajectories, open_checked  # noqa: E402
from gentp_cli.train.metrics import PredicateCounter  # noqa: E402
from gentp_cli.train.transition import load_frozen_representation  # noqa: E402


def visible_recall(unary, binary, f) -> dict[str, np.ndarray]:
    """Per predicate, counts [visible?][recalled?] of its true atoms in frame batch ``f``."""
    seen = f["masks"].sum(dim=(2, 3)) > 0.5                        # (B, K)
    pair = (seen.unsqueeze(2) & seen.unsqueeze(1)).unsqueeze(-1)    # (B, K, K, 1)
    out = {}
    for logits, labels, vis, names in ((unary, f["unary"], seen.unsqueeze(-1), UNARY),
                                       (binary, f["binary"], pair, BINARY)):
        vis = vis.expand_as(labels)
        for p, name in enumerate(names):
            true = labels[..., p] == 1
            c = np.zeros((2, 2), np.int64)
            np.add.at(c, (vis[..., p][true].long().numpy(), (logits[..., p][true] > 0).long().numpy()), 1)
            out[name] = c
    return out


def visible_unary(unary, f) -> tuple[np.ndarray, np.ndarray]:
    """Unary logits (B, K, U) and labels of the objects visible in frame batch ``f`` -> (n, U) each."""
    seen = (f["masks"].sum(dim=(2, 3)) > 0.5) & f["valid"]
    return unary[seen].numpy(), f["unary"][seen].numpy()


def auc(scores: np.ndarray, labels: np.ndarray) -> float:
    """Area under the ROC curve of ``scores`` (n,) for the boolean ``labels`` (n,) (NaN if one class)."""
    pos, neg = scores[labels], scores[~labels]
    if not len(pos) or not len(neg):
        return float("nan")
    neg = np.sort(neg)
    below, upto = np.searchsorted(neg, pos, "left"), np.searchsorted(neg, pos, "right")
    return float((below + 0.5 * (upto - below)).sum() / (len(pos) * len(neg)))


@torch.no_grad()
def read_states(rep, trajs, every: int) -> tuple[PredicateCounter, dict[str, np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """Decode every state of every ``every``-th trajectory: confusion counts, visible recall and
    the visible objects' unary logits and labels."""
    c, vis, logits, labels = PredicateCounter(), {}, [], []
    for i in range(0, len(trajs.length), every):
        frames, _ = trajs.window_batch(np.asarray([[i, 0]]), int(trajs.length[i]), "cpu")
        for f in frames:
            u, b = rep.decode_symbols(rep.encode(f))
            c.update(u, b, f)
            for name, counts in visible_recall(u, b, f).items():
                vis[name] = vis.get(name, 0) + counts
            lg, lb = visible_unary(u, f)
            logits.append(lg)
            labels.append(lb)
    return c, vis, (np.concatenate(logits), np.concatenate(labels))


def load(model: Path, data: Path | None):
    """(task, label, representation, trajectories) from a transition or representation checkpoint."""
    if data is None:
        cfg, m, trajs = load_checkpoint(model)
        return cfg["task"], cfg["method"], m.rep, trajs
    rep, _ = load_frozen_representation(model)
    rep.eval()
    ds = open_checked(data, "explore")
    trajs = load_trajectories(ds, rep.cfg.input_size, rep.cfg.max_objects)
    return ds.config["task"], model.name, rep, trajs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("model", type=Path, help="a transition checkpoint, or a representation one with --data")
    ap.add_argument("--data", type=Path, help="exploration dataset (with a representation checkpoint)")
    ap.add_argument("--every", type=int, default=10, help="use every N-th trajectory")
    ap.add_argument("--label", default=None, help="the key's label (default: the method or the folder's name)")
    a = ap.parse_args()
    torch.set_num_threads(1)
    task, label, rep, trajs = load(a.model, a.data)
    label = a.label or label
    c, vis, (logits, labels) = read_states(rep, trajs, a.every)
    s = c.summary()
    key = f"diag.rep_on_explore.{task}.{label}"
    cmd = f"python benchmarks/rep_on_explore_diag.py {a.model}" + (f" --data {a.data}" if a.data else "") \
        + f" --every {a.every}" + (f" --label {a.label}" if a.label else "")
    for p, name in enumerate(c.names):
        pos = int(c.conf[p][1].sum())
        if f"f1/{name}" not in s or pos == 0:              # no true atom: F1 says nothing
            continue
        v = vis[name]
        print(f"{name}: acc {s[f'acc/{name}']:.3f}, F1 {s[f'f1/{name}']:.3f} ({pos} true atoms; recalled "
              f"{v[1, 1]}/{v[1].sum()} visible, {v[0, 1]}/{v[0].sum()} hidden)")
        record(f"{key}.f1.{name}", round(s[f"f1/{name}"], 4), "fraction", cmd,
               f"frozen representation {a.model} on the real frames of {a.data or 'its exploration data'}")
        record(f"{key}.positives.{name}", pos, "atoms", cmd)
        if name in UNARY:
            j = UNARY.index(name)
            true, false = labels[:, j] == 1, labels[:, j] == 0
            a_uc, fpr = auc(logits[:, j][true | false], true[true | false]), float((logits[:, j][false] > 0).mean())
            print(f"  visible: AUC {a_uc:.3f}, false positives {fpr:.3f} of {int(false.sum())} false atoms")
            record(f"{key}.auc_visible.{name}", round(a_uc, 4), "fraction", cmd)
            record(f"{key}.fpr_visible.{name}", round(fpr, 4), "fraction", cmd)
    print(json.dumps({"task": task, "label": label}))


if __name__ == "__main__":
    main()
