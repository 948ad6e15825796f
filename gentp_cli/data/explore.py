"""One shard of the exploration (experience) dataset: random skills from the task's start states.

As in the paper (Sec. IV-D): the skill is random but never the same twice in a row, the target
is a random name of the task (role or fixture), and the pixel is uniform inside the target's
true mask. A target with no visible pixel is recorded as the failure ``target not visible``
without moving. Failed skills are kept: they are experience too.

Beyond the paper (off by default), ``floor_share`` of the skills that release something at the
target (place, pour) draw their pixel from the floor of a target deeper than ``DEEP`` instead
(mask pixels within ``FLOOR_BAND`` of the lowest back-projected point): from above, a
container's floor is a sliver of its mask, and with uniform pixels 300 trajectories per layout
put the towel inside the microwave in none of 6300 states.

Beyond the paper (off by default), ``skill_choice`` thompson draws the skill from its success so
far in the current symbolic context (:mod:`.skill_odds`; a skill may then follow itself); the
counts carry over the trajectories of one shard and restart with the next, so a shard still
depends only on its range and the config. Likewise ``target_choice`` success draws the target in
proportion to the skill's success rate at it in that context (:mod:`.target_odds`). And with
``start_flags`` p a trajectory starts with each object's state flag (a food cooked, a towel soaked)
already on with probability p (:func:`start_flags`; the trajectory's ``start_flags`` attribute).

Trajectory ``i`` explores layout ``layouts[i % len(layouts)]`` with the seed (dataset seed, i),
so any prefix of the dataset is balanced over layouts and shard ``k`` depends only on its range.
Its random draws come from that seed alone; its physics does not quite: the trajectories of one
shard share one scene, reset but rebuilt only at the shard's start, and a plain reset carries the
physics scene over (``sim.episode.reset_episode``, which eval uses, rebuilds it every episode). The
bytes of a shard are the same for any number of workers, since a shard always runs whole.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path
from typing import Callable

import numpy as np

from ..config import ExploreDataConfig
from ..errors import UserError
from .h5io import put_all, write_file
from .labels import truth_from_dense
from .schema import NOT_VISIBLE, SKILLS
from .skill_odds import SkillOdds, context
from .snapshot import object_table, snapshot, stack
from .target_odds import TargetOdds

#: The paper's small Seen subset (1 food, 2 household objects, 1 bowl) plus the towel and the pan
#: the kitchen and cooking tasks need, handed to the task's roles by category in order.
DEFAULT_OBJECTS = {"food": ("food_apple_00",), "household": ("household_can_00", "household_box_00"),
                   "bowl": ("bowl_00",), "towel": ("towel_0",), "pan": ("pan_0",)}
_ENV: dict = {}
#: Skills that release what is held at the target; ``floor_share`` of them aim at its floor.
RELEASE_SKILLS = ("place", "pour")
FLOOR_BAND = 0.03          # m above the lowest visible point of the target that counts as its floor
DEEP = 0.05                # m: a target whose visible surface spans more height than this has a floor


def resolve(cfg: ExploreDataConfig) -> ExploreDataConfig:
    """The config with the task checked and ``layouts`` / ``objects`` made explicit names (with
    ``object_set``, the set checked and ``objects`` left empty)."""
    from ..objects.library import load_library
    from ..sim.instances import choose_instances
    from ..sim.spec import load_spec
    spec = load_spec(cfg.task)
    layouts = tuple(spec.layout(x).name for x in cfg.layouts) if cfg.layouts else tuple(l.name for l in spec.layouts)
    if len(set(layouts)) != len(layouts):
        raise UserError(f"--layouts names a layout twice ({', '.join(cfg.layouts)}); give each once")
    if cfg.object_set:
        library = load_library()
        if cfg.object_set not in library.sets:
            raise UserError(f"unknown --object-set {cfg.object_set!r}; valid: {', '.join(library.sets)}")
        choose_instances(spec.roles, library, cfg.object_set, np.random.default_rng(0))   # a role it cannot fill
        return cfg.with_overrides(layouts=layouts)
    objects = cfg.objects
    if not objects:
        taken = Counter()
        objects = []
        for cat in spec.roles.values():
            pool = DEFAULT_OBJECTS[cat]
            objects.append(pool[taken[cat] % len(pool)])
            taken[cat] += 1
    chosen = choose_instances(spec.roles, load_library(), list(objects), np.random.default_rng(0))
    return cfg.with_overrides(layouts=layouts, objects=tuple(i.name for i in chosen.values()))


def n_trajectories(cfg: ExploreDataConfig) -> int:
    """Trajectories in the whole dataset: per layout times layouts."""
    return cfg.trajectories * len(cfg.layouts)


def _env(cfg: ExploreDataConfig):
    key = (cfg.task, cfg.objects, cfg.object_set, cfg.image_size, cfg.held_tilt)
    if key not in _ENV:
        from ..sim.oracle_bench import make_env
        objects = cfg.object_set or list(cfg.objects)     # a set: each reset draws from it by its seed
        _ENV[key] = make_env(cfg.task, objects, image_size=cfg.image_size, held_tilt=cfg.held_tilt)
    return _ENV[key]


def floor_pixels(frame, mask: np.ndarray) -> np.ndarray:
    """(M, 2) pixels of ``mask`` whose world point lies within ``FLOOR_BAND`` of its lowest one,
    when the visible surface spans more than ``DEEP`` in height (a container); else, and when no
    pixel has depth, the whole mask (a flat or low target: its sides are not a floor)."""
    from ..sim.camera import backproject
    rc = np.argwhere(mask & (frame.depth > 0))
    if len(rc) == 0:
        return np.argwhere(mask)
    z = backproject(rc, frame.depth[rc[:, 0], rc[:, 1]], frame.K, frame.extrinsic)[:, 2]
    if z.max() - z.min() <= DEEP:
        return np.argwhere(mask)
    return rc[z <= z.min() + FLOOR_BAND]


def _choose(rng: np.random.Generator, frame, names, prev: str | None, floor_share: float = 0.0,
            skill: str | None = None, targets: TargetOdds | None = None,
            ctx: tuple[str, ...] = ()) -> tuple[str, str, tuple[int, int] | None]:
    """Skill (not ``prev``; ``skill`` when given), target name (uniform, or drawn from ``targets``
    in context ``ctx``) and a pixel uniform in its true mask, or with probability ``floor_share``
    for a release skill in its floor (None if invisible)."""
    if skill is None:
        skills = [s for s in SKILLS if s != prev]
        skill = skills[int(rng.integers(len(skills)))]
    target = targets.draw(rng, skill, names, ctx) if targets is not None else names[int(rng.integers(len(names)))]
    rc = np.argwhere(frame.masks[target])
    if len(rc) == 0:
        return skill, target, None
    if floor_share > 0 and skill in RELEASE_SKILLS and rng.random() < floor_share:
        rc = floor_pixels(frame, frame.masks[target])
    j = int(rng.integers(len(rc)))
    return skill, target, (int(rc[j][0]), int(rc[j][1]))


def run_trajectory(env, cfg: ExploreDataConfig, i: int, rebuild: bool, tick: Callable[[int], None],
                   odds: SkillOdds | None = None, targets: TargetOdds | None = None) -> dict:
    """Reset for trajectory ``i`` and explore ``cfg.steps`` skills; arrays and attributes. With
    ``odds`` (``skill_choice`` thompson) the skill is drawn from its success counts, with ``targets``
    (``target_choice`` success) the target from its own; both are updated here."""
    from ..sim.skills import execute
    ss = np.random.SeedSequence([cfg.seed, i])
    seed = int(ss.generate_state(1)[0] % (2**31 - 1))
    rng = np.random.default_rng(ss.spawn(1)[0])
    layout = cfg.layouts[i % len(cfg.layouts)]
    env.reset(seed=seed, options={"layout": layout, **({"reconfigure": True} if rebuild else {})})
    flags_on = start_flags(env, np.random.default_rng(ss.spawn(1)[0]), cfg.start_flags) if cfg.start_flags > 0 else None
    names = list(env.task.names)
    frame = env.observe()
    points, acts, prev = [snapshot(env, frame, names, len(names))], [], None
    adaptive = odds is not None or targets is not None
    for _ in range(cfg.steps):
        ctx = context(points[-1]["labels/unary"], points[-1]["labels/binary"]) if adaptive else ()
        drawn = odds.draw(rng, ctx) if odds is not None else None
        skill, target, pixel = _choose(rng, frame, names, prev, cfg.floor_share, drawn, targets, ctx)
        prev = skill
        if pixel is None:
            acts.append((skill, target, (-1, -1), (np.nan,) * 3, False, NOT_VISIBLE, 0, ""))
        else:
            r = execute(env, frame, skill, pixel)
            if odds is not None:
                odds.update(ctx, skill, r.success)
            point = r.point if r.point is not None else (np.nan,) * 3
            acts.append((skill, target, r.pixel, point, r.success, r.reason, r.steps,
                         ",".join(f"{a}:{b}" for a, b in r.effects)))
        if targets is not None:                       # an invisible target counts as a failure
            targets.update(ctx, skill, target, bool(acts[-1][4]))
        frame = env.observe()
        points.append(snapshot(env, frame, names, len(names)))
        tick(1)
    return {"arrays": _arrays(points, acts, names, env), "seed": seed, "layout": layout, "names": names,
            "start_flags": flags_on}


def start_flags(env, rng: np.random.Generator, share: float) -> list[str]:
    """Turn on, with probability ``share`` each, the flag that the kitchen's rules can set on every
    role (``sim.effects.FLAG_OF_CATEGORY``: a food's cooked, a towel's soaked), in role order; the
    ``role:flag`` pairs turned on. The object is recoloured as the rule itself would."""
    from ..sim.effects import FLAG_OF_CATEGORY, set_flag
    on = []
    for role, inst in env.assignment.items():
        flag = FLAG_OF_CATEGORY.get(inst.category)
        if flag is not None and rng.random() < share:
            set_flag(env, role, flag, True)
            on.append(f"{role}:{flag}")
    return on


def _arrays(points: list[dict], acts: list[tuple], names: list[str], env) -> dict:
    arrays = stack(points)
    arrays.update(object_table(env, names, len(names)))
    skill, target, pixel, point, ok, reason, steps, effects = zip(*acts)
    arrays["actions/skill"] = np.array([SKILLS.index(s) for s in skill], dtype=np.int8)
    arrays["actions/target"] = np.array([names.index(t) for t in target], dtype=np.int16)
    arrays["actions/pixel"] = np.array(pixel, dtype=np.int16)
    arrays["actions/point"] = np.array(point, dtype=np.float32)
    arrays["success"] = np.array(ok, dtype=bool)
    arrays["reason"] = np.array(reason, dtype="S")
    arrays["skill_steps"] = np.array(steps, dtype=np.int32)
    arrays["effects"] = np.array(effects, dtype="S")
    arrays["terminated"] = np.zeros(len(acts), dtype=bool)
    arrays["truncated"] = np.arange(len(acts)) == len(acts) - 1
    truth = [truth_from_dense(u, b, names) for u, b in zip(arrays["labels/unary"], arrays["labels/binary"])]
    arrays["predicates"] = np.array([list(t.values()) for t in truth], dtype=bool)
    arrays["_atoms"] = np.array(list(truth[0]), dtype="S")
    return arrays


def generate_shard(cfg: ExploreDataConfig, split: str, start: int, stop: int, path: Path,
                   tick: Callable[[int], None]) -> dict:
    """Trajectories ``start:stop`` into the HDF5 file ``path`` as ``traj_<i>`` groups; the stats."""
    env = _env(cfg)
    odds = SkillOdds(SKILLS) if cfg.skill_choice == "thompson" else None
    targets = TargetOdds() if cfg.target_choice == "success" else None
    trajs = [run_trajectory(env, cfg, i, rebuild=(i == start), tick=tick, odds=odds, targets=targets)
             for i in range(start, stop)]

    def fill(h5):
        h5.attrs.update({"kind": "explore", "split": split, "start": start, "stop": stop, "task": cfg.task})
        for i, t in zip(range(start, stop), trajs):
            g = h5.create_group(f"traj_{i}", track_order=True)
            g.attrs.update({"episode_id": i, "seed": t["seed"], "layout": t["layout"], "task": cfg.task,
                            "skills": ",".join(SKILLS)})
            if t["start_flags"] is not None:
                g.attrs["start_flags"] = ",".join(t["start_flags"])
            arrays = dict(t["arrays"])
            atoms = arrays.pop("_atoms")
            put_all(g, arrays)
            g["predicates"].attrs["atoms"] = atoms
    sha, size = write_file(path, fill)
    return {"sha256": sha, "bytes": size, "items": stop - start, "steps": cfg.steps * (stop - start),
            "stats": _stats(trajs)}


def _stats(trajs: list[dict]) -> dict:
    reasons, layouts, per_skill = Counter(), Counter(), {s: [0, 0] for s in SKILLS}
    for t in trajs:
        a = t["arrays"]
        layouts[t["layout"]] += 1
        for s, ok, r in zip(a["actions/skill"], a["success"], a["reason"]):
            reasons[r.decode()] += 1
            per_skill[SKILLS[int(s)]][0 if ok else 1] += 1
    return {"reasons": dict(sorted(reasons.items())), "layouts": dict(sorted(layouts.items())),
            "skills": per_skill}
