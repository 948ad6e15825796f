"""Task specs: declarative TOML files in ``tasks/`` that define a task's fixtures, object roles,
initial-state and goal predicates, layouts and the regions in which initial poses are randomized.

A new spec file needs no code change: :func:`list_specs` finds it and the simulator registers an
env id for it.
"""

from __future__ import annotations

import hashlib
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import UserError
from ..paths import tasks_dir
from .. import symbols

#: Fixture types the kitchen can build (see :mod:`gentp_cli.sim.fixtures`).
FIXTURE_TYPES = ("counter", "sink", "stove", "microwave", "table")
#: Object categories a role can draw instances from.
ROLE_CATEGORIES = ("food", "household", "bowl", "towel", "pan")
SKILLS = ("pick", "place", "pour")


@dataclass(frozen=True)
class Placement:
    """Where a role starts: on a fixture (optionally at an offset), jittered in a region."""

    on: str
    at: tuple[float, float] | None = None
    region: tuple[tuple[float, float], tuple[float, float]] = ((0.0, 0.0), (0.0, 0.0))
    yaw: tuple[float, float] = (-math.pi, math.pi)
    top: bool = False
    """On the roof over the fixture's cavity (the microwave's: :func:`~.fixtures.roof`), not inside it."""


@dataclass(frozen=True)
class Layout:
    """One arrangement of the fixtures (xy on the counter) and of the roles' start regions."""

    name: str
    fixtures: dict[str, tuple[float, float]]
    place: dict[str, Placement]


@dataclass(frozen=True)
class OracleStep:
    skill: str
    target: str


@dataclass(frozen=True)
class TaskSpec:
    """A whole task: what the env builds, where things start and what the goal is."""

    name: str
    env_id: str
    environment: str
    description: str
    roles: dict[str, str]            # role name -> category
    layouts: tuple[Layout, ...]
    init: str
    goal: str
    max_plan_depth: int
    oracle: tuple[OracleStep, ...]
    path: Path = field(default=Path("."), compare=False)

    @property
    def fixture_names(self) -> tuple[str, ...]:
        """Every fixture of the task (the counter always), in a stable order."""
        names = {"counter"}
        for lay in self.layouts:
            names.update(lay.fixtures)
        return tuple(n for n in FIXTURE_TYPES if n in names)

    @property
    def names(self) -> tuple[str, ...]:
        """Every name a goal may use: the roles, then the fixtures."""
        return tuple(self.roles) + self.fixture_names

    def layout(self, which: str | int | None) -> Layout:
        """A layout by name, by 1-based number, or the first one when ``which`` is None."""
        if which is None:
            return self.layouts[0]
        for i, lay in enumerate(self.layouts, start=1):
            if str(which) in (lay.name, str(i)):
                return lay
        valid = ", ".join(f"{i} ({l.name})" for i, l in enumerate(self.layouts, 1))
        raise UserError(f"task '{self.name}' has no layout '{which}'; valid: {valid}")


def list_specs(folder: Path | None = None) -> dict[str, Path]:
    """Spec name -> file, for every ``*.toml`` in the tasks folder."""
    folder = folder or tasks_dir()
    return {p.stem: p for p in sorted(folder.glob("*.toml"))}


def load_spec(name_or_path: str | Path) -> TaskSpec:
    """Load and validate a spec by task name (``cooking``) or by path to a TOML file."""
    path = Path(name_or_path)
    if not (path.suffix == ".toml" and path.exists()):
        specs = list_specs()
        if str(name_or_path) not in specs:
            raise UserError(f"unknown task '{name_or_path}'; valid: {', '.join(specs) or '(none in tasks/)'}")
        path = specs[str(name_or_path)]
    try:
        raw = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as e:
        raise UserError(f"malformed task spec {path}: {e}") from None
    return _parse(raw, path)


def spec_digest(name_or_path: str | Path) -> str:
    """sha256 of a task spec's TOML file: exploration data records it, so that data of an older
    version of the spec (other placements, fixtures...) is not taken for this one's."""
    path = Path(name_or_path)
    if not (path.suffix == ".toml" and path.exists()):
        load_spec(name_or_path)                       # UserError for an unknown task
        path = list_specs()[str(name_or_path)]
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _need(raw: dict, key: str, kind: type, path: Path):
    if key not in raw:
        raise UserError(f"task spec {path} is missing '{key}'")
    if not isinstance(raw[key], kind):
        raise UserError(f"task spec {path}: '{key}' must be a {kind.__name__}")
    return raw[key]


def _parse(raw: dict, path: Path) -> TaskSpec:
    name = _need(raw, "name", str, path)
    roles_raw = _need(raw, "roles", dict, path)
    roles = {}
    for role, body in roles_raw.items():
        cat = body.get("category") if isinstance(body, dict) else None
        if cat not in ROLE_CATEGORIES:
            raise UserError(f"task spec {path}: role '{role}' has category {cat!r}; valid: {', '.join(ROLE_CATEGORIES)}")
        if role in FIXTURE_TYPES:
            raise UserError(f"task spec {path}: role name '{role}' clashes with a fixture name")
        roles[role] = cat
    layouts = tuple(_parse_layout(i, lay, roles, path) for i, lay in enumerate(_need(raw, "layouts", list, path)))
    if not layouts:
        raise UserError(f"task spec {path}: 'layouts' is empty; give at least one [[layouts]] table")
    spec = TaskSpec(
        name=name, env_id=raw.get("env_id", f"GenTP-{name.capitalize()}-v0"),
        environment=raw.get("environment", name), description=raw.get("description", ""),
        roles=roles, layouts=layouts, init=_need(raw, "init", str, path), goal=_need(raw, "goal", str, path),
        max_plan_depth=int(raw.get("max_plan_depth", 4)),
        oracle=tuple(_parse_oracle(s, path) for s in raw.get("oracle", [])), path=path)
    for key in ("init", "goal"):
        try:
            symbols.parse_goal(getattr(spec, key), spec.names)
        except UserError as e:
            raise UserError(f"task spec {path}: '{key}': {e}") from None
    for step in spec.oracle:
        if step.target not in spec.names:
            raise UserError(f"task spec {path}: oracle step '{step.skill} {step.target}' names no role or fixture; "
                            f"valid: {', '.join(spec.names)}")
    return spec


def check_goal(task: str, text: str) -> tuple[TaskSpec, symbols.Goal]:
    """The task spec and ``text`` parsed as a goal over its roles; UserError for an unknown task or
    a bad goal. Cheap (no torch, no simulator): the CLI calls it before loading anything."""
    spec = load_spec(task)
    return spec, symbols.parse_goal(text, spec.names)


def _parse_layout(i: int, lay: dict, roles: dict[str, str], path: Path) -> Layout:
    fixtures = {}
    for fx, xy in lay.get("fixtures", {}).items():
        if fx not in FIXTURE_TYPES or fx == "counter":
            raise UserError(f"task spec {path}: layout {i + 1} places unknown fixture '{fx}'; "
                            f"valid: {', '.join(FIXTURE_TYPES[1:])}")
        fixtures[fx] = (float(xy[0]), float(xy[1]))
    place = {}
    for role, p in lay.get("place", {}).items():
        if role not in roles:
            raise UserError(f"task spec {path}: layout {i + 1} places '{role}', which is not a role; valid: {', '.join(roles)}")
        on = p.get("on", "counter")
        if on not in fixtures and on != "counter" and on not in roles:
            raise UserError(f"task spec {path}: '{role}' is placed on '{on}', which this layout does not have")
        region = tuple(tuple(float(v) for v in r) for r in p.get("region", [[0, 0], [0, 0]]))
        place[role] = Placement(on=on, at=tuple(p["at"]) if "at" in p else None, region=region,
                                yaw=tuple(p.get("yaw", [-math.pi, math.pi])))
    missing = [r for r in roles if r not in place]
    if missing:
        raise UserError(f"task spec {path}: layout {i + 1} does not place role(s) {', '.join(missing)}")
    return Layout(name=str(lay.get("name", f"l{i + 1}")), fixtures=fixtures, place=place)


def _parse_oracle(step: str, path: Path) -> OracleStep:
    parts = str(step).split()
    if len(parts) != 2 or parts[0] not in SKILLS:
        raise UserError(f"task spec {path}: oracle step '{step}' must be '<skill> <target>' with skill in {', '.join(SKILLS)}")
    return OracleStep(skill=parts[0], target=parts[1])
