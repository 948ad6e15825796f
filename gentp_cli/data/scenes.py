"""Random static scenes of the pretraining set: which instances, where they stand, their states.

A :class:`Scene` is a random subset of an object set's instances (roles ``food0``, ``bowl1``,
...) in one of the kitchen's fixture arrangements, all five fixtures present. Each frame of a
scene draws a fresh :class:`~gentp_cli.sim.spec.Layout`: every object goes on a random fixture
(counter, into the sink or the microwave, on the microwave's roof, on the stove's burner or the
table), into a bowl or the pan of the scene, or on top of another object; positions avoid
overlaps on the same base. Physics settles the rest, and the labels are read from the settled
state, so a stack that topples is labelled as it lies.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config import PretrainDataConfig
from ..objects.library import Instance, Library
from ..sim.fixtures import FixtureGeometry, fixture_geometry, roof
from ..sim.spec import FIXTURE_TYPES, ROLE_CATEGORIES, Layout, Placement, TaskSpec
from ..sim.state import object_cavity
from .coverage import COUNTER_REGION

#: Fixture positions on the counter: the kitchen tasks' layout and the three cooking layouts,
#: each completed with the fixtures it lacks (so every predicate over every fixture occurs).
ARRANGEMENTS: dict[str, dict[str, tuple[float, float]]] = {
    "kitchen": {"sink": (-0.17, -0.38), "stove": (-0.17, 0.37), "microwave": (0.03, 0.0), "table": (-0.24, 0.0)},
    "l1": {"stove": (-0.17, 0.30), "table": (-0.17, -0.30), "microwave": (0.18, 0.30), "sink": (0.14, -0.30)},
    "l2": {"stove": (-0.17, -0.30), "table": (-0.05, 0.0), "microwave": (0.18, 0.33), "sink": (-0.17, 0.33)},
    "l3": {"stove": (-0.05, 0.0), "table": (-0.17, 0.30), "sink": (-0.17, -0.33), "microwave": (0.25, 0.0)},
}
CATEGORY_WEIGHTS = {"food": 0.28, "household": 0.24, "bowl": 0.20, "towel": 0.14, "pan": 0.14}
CONTAINERS = ("bowl", "pan")
STACK_BASES = ("household", "towel", "food")
GAP = 0.01                                        # m kept between footprints
TRIES = 25


@dataclass(frozen=True)
class Scene:
    """One drawn instance set in one fixture arrangement."""

    arrangement: str
    instances: dict[str, Instance]      # role -> instance, roles in ROLE_CATEGORIES order

    @property
    def roles(self) -> dict[str, str]:
        return {r: i.category for r, i in self.instances.items()}

    @property
    def names(self) -> tuple[str, ...]:
        """Roles, then every fixture."""
        return tuple(self.instances) + FIXTURE_TYPES

    def spec(self) -> TaskSpec:
        """A task spec for the env: these roles, all fixtures in this arrangement, a trivial goal."""
        place = {r: Placement("counter") for r in self.instances}     # unused: each frame passes its own
        lay = Layout(self.arrangement, ARRANGEMENTS[self.arrangement], place)
        return TaskSpec(name="pretrain", env_id="GenTP-Pretrain-v0", environment="pretrain",
                        description="random scenes for representation pretraining", roles=self.roles,
                        layouts=(lay,), init="!InHand(counter)", goal="!InHand(counter)", max_plan_depth=1,
                        oracle=())


def draw_scene(library: Library, cfg: PretrainDataConfig, rng: np.random.Generator) -> Scene:
    """A random subset of ``cfg.objects`` (``cfg.objects_per_scene`` instances) and an arrangement."""
    pools = {c: list(library.of_set(cfg.objects, c)) for c in ROLE_CATEGORIES}
    lo, hi = cfg.objects_per_scene
    counts = dict.fromkeys(ROLE_CATEGORIES, 0)
    for _ in range(int(rng.integers(lo, hi + 1))):
        open_ = [c for c in ROLE_CATEGORIES if counts[c] < len(pools[c])]
        if not open_:
            break
        w = np.array([CATEGORY_WEIGHTS[c] for c in open_])
        counts[open_[int(rng.choice(len(open_), p=w / w.sum()))]] += 1
    instances = {}
    for cat in ROLE_CATEGORIES:
        for k, idx in enumerate(sorted(rng.choice(len(pools[cat]), size=counts[cat], replace=False).tolist())):
            instances[f"{cat}{k}"] = pools[cat][idx]
    names = sorted(ARRANGEMENTS)
    return Scene(names[int(rng.integers(len(names)))], instances)


def radius(inst: Instance) -> float:
    """Footprint radius used to keep objects apart (as the task layouts do)."""
    return 0.5 * math.hypot(inst.extents[0], inst.extents[1]) * 0.8


def _xy_range(lo, hi, shrink: float) -> tuple[tuple[float, float], tuple[float, float]] | None:
    x0, x1, y0, y1 = lo[0] + shrink, hi[0] - shrink, lo[1] + shrink, hi[1] - shrink
    return ((x0, x1), (y0, y1)) if x0 <= x1 and y0 <= y1 else None


def _fixture_range(geom: FixtureGeometry, r: float):
    """Fixture-frame xy range for the centre of an object of radius ``r``, or None if it cannot go."""
    if geom.cavity is not None:                      # sink, microwave: must fit inside
        return _xy_range(geom.cavity[0], geom.cavity[1], r + 0.005)
    if geom.support is not None:                     # stove: centre on the burner
        lo, hi = geom.support
    else:                                            # table: centre on the top
        lo = np.min([np.subtract(p.center, p.half) for p in geom.parts], axis=0)
        hi = np.max([np.add(p.center, p.half) for p in geom.parts], axis=0)
    return _top_range(lo, hi, r)


def _top_range(lo, hi, r: float):
    """The xy range for the centre of an object of radius ``r`` standing on the top face (lo, hi)."""
    return _xy_range(lo, hi, min(r, 0.35 * (hi[0] - lo[0])))


def _roof_range(geom: FixtureGeometry, r: float):
    """Fixture-frame xy range for the centre of an object of radius ``r`` on the roof over ``geom``'s cavity."""
    return _top_range(*roof(geom), r)


def _footprint(geom: FixtureGeometry, xy) -> tuple[np.ndarray, np.ndarray]:
    lo = np.min([np.subtract(p.center, p.half) for p in geom.parts], axis=0)[:2] + xy
    hi = np.max([np.add(p.center, p.half) for p in geom.parts], axis=0)[:2] + xy
    return lo, hi


def _surface(base: str, top: bool) -> str:
    """The key objects on one surface share: a fixture's roof is not its cavity."""
    return f"{base}/roof" if top else base


class _Planner:
    """Where each object of one frame goes; keeps footprints apart per base."""

    def __init__(self, scene: Scene, rng: np.random.Generator, p_roof: float = 0.0):
        self.scene, self.rng, self.p_roof = scene, rng, p_roof
        self.fixtures = ARRANGEMENTS[scene.arrangement]
        self.geoms = {n: fixture_geometry(n) for n in FIXTURE_TYPES}
        self.occupied: dict[str, list[tuple[float, float, float]]] = {}   # base -> (x, y, r) world
        self.place: dict[str, Placement] = {}
        self.world: dict[str, tuple[float, float, float]] = {}             # role -> (x, y, yaw)

    def _free(self, base: str, x: float, y: float, r: float) -> bool:
        return all(math.hypot(x - ox, y - oy) > r + orad + GAP for ox, oy, orad in self.occupied.get(base, []))

    def _clear_of_fixtures(self, x: float, y: float, r: float) -> bool:
        for name, xy in self.fixtures.items():
            lo, hi = _footprint(self.geoms[name], np.asarray(xy))
            if lo[0] - r - GAP < x < hi[0] + r + GAP and lo[1] - r - GAP < y < hi[1] + r + GAP:
                return False
        return True

    def _commit(self, role: str, base: str, x: float, y: float, at: tuple[float, float], top: bool = False) -> None:
        yaw = float(self.rng.uniform(-math.pi, math.pi))
        self.place[role] = Placement(on=base, at=(float(at[0]), float(at[1])), region=((0.0, 0.0), (0.0, 0.0)),
                                     yaw=(yaw, yaw), top=top)
        self.occupied.setdefault(_surface(base, top), []).append((x, y, radius(self.scene.instances[role])))
        self.world[role] = (x, y, yaw)

    def on_fixture(self, role: str) -> bool:
        """Put ``role`` on a random fixture that can take it -- on the roof over a fixture's cavity
        (the microwave's) with chance ``p_roof``, else inside it; False when none can."""
        r = radius(self.scene.instances[role])
        for base in self.rng.permutation(FIXTURE_TYPES).tolist():
            top = roof(self.geoms[base]) is not None and bool(self.rng.random() < self.p_roof)
            if base == "counter":
                rng_xy, origin = COUNTER_REGION, np.zeros(2)
            else:
                span = _roof_range if top else _fixture_range
                rng_xy, origin = span(self.geoms[base], r), np.asarray(self.fixtures[base])
            if rng_xy is None:
                continue
            for _ in range(TRIES):
                dx, dy = self.rng.uniform(*rng_xy[0]), self.rng.uniform(*rng_xy[1])
                x, y = origin[0] + dx, origin[1] + dy
                if self._free(_surface(base, top), x, y, r) and (base != "counter" or self._clear_of_fixtures(x, y, r)):
                    self._commit(role, base, x, y, (dx, dy), top)
                    return True
        return False

    def in_container(self, role: str) -> bool:
        """Put ``role`` into a free bowl or pan it fits in; False when there is none."""
        r = radius(self.scene.instances[role])
        options = []
        for c, inst in self.scene.instances.items():
            cav = object_cavity(inst.category, inst.extents)
            if inst.category in CONTAINERS and c in self.world and not self.occupied.get(c):
                room = 0.5 * (cav[1][0] - cav[0][0]) - r
                if room >= 0:
                    options.append((c, cav, room))
        if not options:
            return False
        c, cav, room = options[int(self.rng.integers(len(options)))]
        cx, cy, yaw = self.world[c]
        local = 0.5 * (np.asarray(cav[0][:2]) + np.asarray(cav[1][:2]))
        off = self.rng.uniform(-room, room, size=2) * 0.7
        at = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]]) @ local + off
        self._commit(role, c, cx + at[0], cy + at[1], (at[0], at[1]))
        return True

    def on_object(self, role: str) -> bool:
        """Stack ``role`` on an object standing on a fixture with nothing on it yet."""
        bases = [b for b, p in self.place.items() if p.on in FIXTURE_TYPES and not self.occupied.get(b)
                 and self.scene.instances[b].category in STACK_BASES]
        if not bases:
            return False
        b = bases[int(self.rng.integers(len(bases)))]
        bx, by, _ = self.world[b]
        off = self.rng.uniform(-0.01, 0.01, size=2)
        self._commit(role, b, bx + off[0], by + off[1], (off[0], off[1]))
        return True


def draw_layout(scene: Scene, cfg: PretrainDataConfig, rng: np.random.Generator) -> Layout:
    """A fresh placement of the scene's objects (containers first, then the rest in random order)."""
    plan = _Planner(scene, rng, cfg.p_roof)
    roles = list(scene.instances)
    containers = [r for r in roles if scene.instances[r].category in CONTAINERS]
    others = [r for r in roles if r not in containers]
    for role in rng.permutation(containers).tolist() + rng.permutation(others).tolist():
        u = rng.random()
        is_container = role in containers
        if not is_container and u < cfg.p_container and plan.in_container(role):
            continue
        if not is_container and u < cfg.p_container + cfg.p_stack and plan.on_object(role):
            continue
        if not plan.on_fixture(role):
            _fallback(plan, role)
    return Layout(scene.arrangement, ARRANGEMENTS[scene.arrangement], plan.place)


def _fallback(plan: _Planner, role: str) -> None:
    """Anywhere on the counter clear of fixtures (overlap allowed): physics sorts it out."""
    r = radius(plan.scene.instances[role])
    for _ in range(200):
        x, y = plan.rng.uniform(*COUNTER_REGION[0]), plan.rng.uniform(*COUNTER_REGION[1])
        if plan._clear_of_fixtures(x, y, r):
            break
    plan._commit(role, "counter", x, y, (x, y))


def draw_flags(scene: Scene, cfg: PretrainDataConfig, rng: np.random.Generator) -> list[tuple[str, str]]:
    """(role, flag) pairs to set: each food Cooked and each towel Soaked with ``cfg.p_state``."""
    out = []
    for role, inst in scene.instances.items():
        flag = {"food": "cooked", "towel": "soaked"}.get(inst.category)
        if flag is not None and rng.random() < cfg.p_state:
            out.append((role, flag))
    return out
