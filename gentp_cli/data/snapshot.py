"""One time point of the simulator as the arrays of :data:`gentp_cli.data.schema.POINT_KEYS`.

The same snapshot serves a pretraining frame and every state of an exploration trajectory:
the rendered frame, every body's pose, box, flags and contacts, the held object and the
dense predicate labels over the given names.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .. import symbols
from .labels import dense_labels
from .schema import DEPTH_SCALE, FLAGS


def body_pose(actor) -> np.ndarray:
    """(7,) float32 position and wxyz quaternion of a ManiSkill actor."""
    return np.concatenate([actor.pose.p[0].cpu().numpy(), actor.pose.q[0].cpu().numpy()]).astype(np.float32)


def object_table(env, names: Sequence[str], n_slots: int) -> dict[str, np.ndarray]:
    """``objects/{names,categories,instances}`` (n_slots,) bytes; fixtures have category ``fixture``."""
    cats, insts = [], []
    for name in names:
        inst = env.assignment.get(name)
        cats.append(inst.category if inst is not None else "fixture")
        insts.append(inst.name if inst is not None else name)
    pad = [""] * (n_slots - len(names))
    return {"objects/names": np.array(list(names) + pad, dtype="S"),
            "objects/categories": np.array(cats + pad, dtype="S"),
            "objects/instances": np.array(insts + pad, dtype="S")}


def _state_arrays(env, state: symbols.SceneState, names: Sequence[str], n: int) -> dict[str, np.ndarray]:
    actors = {**env.actors, **env.fixtures}
    poses = np.zeros((n, 7), dtype=np.float32)
    boxes = np.zeros((n, 2, 3), dtype=np.float64)
    flags = np.zeros((n, len(FLAGS)), dtype=bool)
    contacts = np.zeros((n, n), dtype=bool)
    index = {name: i for i, name in enumerate(names)}
    for i, name in enumerate(names):
        poses[i] = body_pose(actors[name])
        body = state.bodies[name]
        boxes[i] = (body.box.lo, body.box.hi)
        flags[i] = (body.cooked, body.soaked)
    for pair in state.contacts:
        a, b = tuple(pair)
        if a in index and b in index:
            contacts[index[a], index[b]] = contacts[index[b], index[a]] = True
    held = np.int8(index[state.held] if state.held in index else -1)
    return {"state/poses": poses, "state/boxes": boxes, "state/flags": flags, "state/contacts": contacts,
            "state/held": held}


def snapshot(env, frame, names: Sequence[str], n_slots: int) -> dict[str, np.ndarray]:
    """The arrays of one time point: ``frame`` (the env's current render) and the env's state.

    Returns POINT_KEYS -> arrays with ``n_slots`` name slots (names first, then padding).
    """
    h, w = frame.depth.shape
    masks = np.zeros((n_slots, h, w), dtype=bool)
    for i, name in enumerate(names):
        masks[i] = frame.masks[name]
    state = env.symbolic_state()
    unary, binary = dense_labels(symbols.evaluate(state, names), names, n_slots)
    depth = np.round(frame.depth.astype(np.float64) * DEPTH_SCALE)
    out = {"obs/rgb": frame.rgb.astype(np.uint8), "obs/depth": np.clip(depth, 0, 65535).astype(np.uint16),
           "obs/seg": frame.seg.astype(np.int32), "obs/masks": masks,
           "camera/K": frame.K.astype(np.float64), "camera/extrinsic": frame.extrinsic.astype(np.float64)}
    out.update(_state_arrays(env, state, names, n_slots))
    out["labels/unary"], out["labels/binary"] = unary, binary
    return out


def stack(points: Sequence[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """Stack snapshots (or any dicts of equal keys and shapes) along a new leading axis."""
    return {k: np.stack([p[k] for p in points]) for k in points[0]}
