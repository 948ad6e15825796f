"""One shard of the pretraining (scene-understanding) dataset.

Frame ``f`` of a split belongs to scene ``f // frames_per_scene``; a scene's instances and
arrangement come from the seed (dataset seed, split, scene) and each frame's placement, states
and optional pick from (dataset seed, split, scene, frame). A shard starts with a fresh scene
build, so its bytes depend only on the config and its frame range.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np

from ..config import PretrainDataConfig
from .h5io import put, put_all, write_file
from .schema import FIXTURES, SPLIT_IDS
from .snapshot import object_table, snapshot, stack

_ENV: dict = {}


def scene_rng(cfg: PretrainDataConfig, split: str, scene: int, frame: int | None = None) -> np.random.Generator:
    """The generator of a scene (``frame`` None) or of one of its frames."""
    key = [cfg.seed, SPLIT_IDS[split], scene] + ([] if frame is None else [frame + 1])
    return np.random.default_rng(np.random.SeedSequence(key))


def n_slots(cfg: PretrainDataConfig) -> int:
    """Name slots per frame: the most objects a scene can hold plus the fixtures."""
    return cfg.objects_per_scene[1] + len(FIXTURES)


def _env(cfg: PretrainDataConfig, scene):
    """The process's pretraining env (built once per process and image size)."""
    key = ("pretrain", cfg.image_size, cfg.held_tilt)
    if key not in _ENV:
        from ..sim.kitchen_env import KitchenEnv
        _ENV[key] = KitchenEnv(spec=scene.spec(), objects=[i.name for i in scene.instances.values()],
                               image_size=cfg.image_size, held_tilt=cfg.held_tilt)
    return _ENV[key]


def _maybe_pick(env, frame, scene, rng: np.random.Generator, p: float, categories: tuple[str, ...]):
    """With chance ``p`` run the real pick skill on a random visible object of ``categories``; the new frame."""
    if rng.random() >= p:
        return frame
    from ..sim.oracle import pick_pixel
    from ..sim.skills import execute
    roles = [r for r, i in scene.instances.items() if i.category in categories and frame.masks[r].any()]
    if not roles:
        return frame
    role = roles[int(rng.integers(len(roles)))]
    pixel = pick_pixel(env, frame, role)
    if pixel is None:
        return frame
    execute(env, frame, "pick", pixel)
    return env.observe()


def render_frame(env, scene, cfg: PretrainDataConfig, rng: np.random.Generator, rebuild: bool) -> dict:
    """Place the scene afresh, settle, set states, maybe pick, render: one snapshot."""
    from ..sim.effects import set_flag
    from .scenes import draw_flags, draw_layout
    layout = draw_layout(scene, cfg, rng)
    env.task = scene.spec()     # the env reads its roles and names from the spec (see the data report)
    options = {"instances": dict(scene.instances), "layout": layout}
    if rebuild:
        options["reconfigure"] = True
    env.reset(seed=int(rng.integers(2**31 - 1)), options=options)
    for role, flag in draw_flags(scene, cfg, rng):
        set_flag(env, role, flag, True)
    frame = _maybe_pick(env, env.observe(), scene, rng, cfg.p_in_hand, cfg.pick_categories)
    names = scene.names
    point = snapshot(env, frame, names, n_slots(cfg))
    point.update(object_table(env, names, n_slots(cfg)))
    return point


def generate_shard(cfg: PretrainDataConfig, split: str, start: int, stop: int, path: Path,
                   tick: Callable[[int], None]) -> dict:
    """Frames ``start:stop`` of ``split`` into the HDF5 file ``path``; returns the shard's stats."""
    from ..objects.library import load_library
    from .scenes import draw_scene
    library = load_library()
    points, meta = [], {"index": [], "scene": [], "arrangement": []}
    env = None
    for f in range(start, stop):
        s, k = divmod(f, cfg.frames_per_scene)
        scene = draw_scene(library, cfg, scene_rng(cfg, split, s))
        env = env or _env(cfg, scene)
        rng = scene_rng(cfg, split, s, k)
        points.append(render_frame(env, scene, cfg, rng, rebuild=(f == start)))
        meta["index"].append(f)
        meta["scene"].append(s)
        meta["arrangement"].append(scene.arrangement)
        tick(1)
    arrays = stack(points)

    def fill(h5):
        h5.attrs.update({"kind": "pretrain", "split": split, "start": start, "stop": stop})
        put_all(h5, arrays)
        put(h5, "frames/index", np.array(meta["index"], dtype=np.int64))
        put(h5, "frames/scene", np.array(meta["scene"], dtype=np.int64))
        put(h5, "frames/arrangement", np.array(meta["arrangement"], dtype="S"))
    sha, size = write_file(path, fill)
    return {"sha256": sha, "bytes": size, "items": stop - start, "stats": _stats(arrays)}


def _stats(arrays: dict) -> dict:
    """Positive and negative label counts per predicate (for the manifest's counts)."""
    from .schema import BINARY, UNARY
    u, b = arrays["labels/unary"], arrays["labels/binary"]
    out = {p: [int((u[..., i] == 1).sum()), int((u[..., i] == 0).sum())] for i, p in enumerate(UNARY)}
    out.update({p: [int((b[..., i] == 1).sum()), int((b[..., i] == 0).sum())] for i, p in enumerate(BINARY)})
    return {"labels": out, "held": int((arrays["state/held"] >= 0).sum())}
