"""Reading the object library: :class:`Instance`, :class:`Library` and :func:`load_library`.

This module only reads ``manifest.json`` (no trimesh or CoACD), so the simulator can load the
library cheaply. Paths in the manifest are relative to the library folder; loaded paths are
absolute.
"""

from __future__ import annotations

import difflib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import UserError
from ..paths import assets_dir
from .catalog import CATEGORIES, SET_NAMES

MANIFEST = "manifest.json"
SCHEMA_VERSION = 1


@dataclass(frozen=True)
class Instance:
    """One object instance of the library, with absolute mesh paths."""

    name: str
    category: str
    split: str
    kind: str
    extents: tuple[float, float, float]
    mass: float
    color: tuple[float, float, float, float]
    visual: Path
    collision: tuple[Path, ...]
    concave: bool
    source: str
    grasp_point: tuple[float, float, float] | None

    @classmethod
    def from_entry(cls, root: Path, entry: dict[str, Any]) -> "Instance":
        """Build from a manifest entry, resolving paths against the library folder ``root``."""
        gp = entry.get("grasp_point")
        return cls(name=entry["name"], category=entry["category"], split=entry["split"], kind=entry["kind"],
                   extents=tuple(float(v) for v in entry["extents"]), mass=float(entry["mass"]),
                   color=tuple(float(v) for v in entry["color"]), visual=(root / entry["visual"]).resolve(),
                   collision=tuple((root / p).resolve() for p in entry["collision"]),
                   concave=bool(entry["concave"]), source=entry["source"],
                   grasp_point=None if gp is None else tuple(float(v) for v in gp))


def _suggest(wanted: str, instances: dict[str, "Instance"]) -> str:
    """Close matches to ``wanted`` plus one example per category, for error messages."""
    close = difflib.get_close_matches(wanted, list(instances), n=3, cutoff=0.6)
    examples: dict[str, str] = {}
    for name in sorted(instances):
        examples.setdefault(instances[name].category, name)
    picks = list(dict.fromkeys(close + list(examples.values())))
    return ", ".join(picks) + f" ({len(instances)} instances in all)"


@dataclass(frozen=True)
class Library:
    """The built object library: instances by name and the named object sets."""

    root: Path
    instances: dict[str, Instance]
    sets: dict[str, tuple[str, ...]]

    def instance(self, name: str) -> Instance:
        """The instance called ``name``; UserError listing a few valid names when unknown."""
        try:
            return self.instances[name]
        except KeyError:
            raise UserError(f"unknown object instance {name!r}: valid names include "
                            f"{_suggest(name, self.instances)}") from None

    def _check_set(self, set_name: str) -> tuple[str, ...]:
        """The names in ``set_name``; UserError naming the valid sets when unknown."""
        if set_name not in self.sets:
            raise UserError(f"unknown object set {set_name!r}: valid sets are {', '.join(self.sets)}")
        return self.sets[set_name]

    def of_set(self, set_name: str, category: str) -> list[Instance]:
        """The instances of ``category`` in the object set ``set_name``, in manifest order."""
        names = self._check_set(set_name)
        if category not in CATEGORIES:
            raise UserError(f"unknown object category {category!r}: valid categories are {', '.join(CATEGORIES)}")
        return [self.instances[n] for n in names if self.instances[n].category == category]

    def resolve(self, objects: str | list[str]) -> list[Instance]:
        """Instances named by a set name, or by instance names (a list, or one comma-separated string).

        Set names may also appear inside a list; duplicates are dropped, order is kept.
        """
        if isinstance(objects, str):
            if objects in self.sets:
                return [self.instances[n] for n in self.sets[objects]]
            items = [s.strip() for s in objects.split(",") if s.strip()]
        else:
            items = [str(s).strip() for s in objects]
        if not items:
            raise UserError(f"no objects given: name an object set ({', '.join(self.sets)}) or instance names")
        names: list[str] = []
        for item in items:
            if item in self.sets:
                names += list(self.sets[item])
            elif item in self.instances:
                names.append(item)
            else:
                raise UserError(f"unknown object set or instance {item!r}: sets are {', '.join(self.sets)}; "
                                f"instances include {_suggest(item, self.instances)}")
        return [self.instances[n] for n in dict.fromkeys(names)]


def body_centre(instance: Instance) -> tuple[float, float, float]:
    """Centre of a round body's footprint in the object frame (the cavity axis of a bowl, cup or pan).

    Round bodies are as wide in Y as their diameter and handles only extend along +X, so the
    axis sits at ``x = (extents_y - extents_x) / 2``; for handle-less objects this is the origin.
    """
    x, y, _z = instance.extents
    return ((y - x) / 2.0 if x > y else 0.0, 0.0, 0.0)


def read_manifest(root: Path) -> dict[str, Any]:
    """The raw manifest dict of the library at ``root``; UserError when it is not built."""
    path = Path(root) / MANIFEST
    if not path.is_file():
        raise UserError(f"object library not built at {root}: run `gentp assets build`")
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise UserError(f"object library manifest {path} is unreadable ({exc}): run `gentp assets build --force`") \
            from None
    if data.get("schema_version") != SCHEMA_VERSION:
        raise UserError(f"object library at {root} has schema {data.get('schema_version')!r}, "
                        f"expected {SCHEMA_VERSION}: run `gentp assets build`")
    return data


def load_library(root: Path | None = None) -> Library:
    """Load the library at ``root`` (default: :func:`gentp_cli.paths.assets_dir`)."""
    root = Path(root) if root is not None else assets_dir()
    data = read_manifest(root)
    root = root.resolve()
    instances = {name: Instance.from_entry(root, e) for name, e in data["instances"].items()}
    sets = {name: tuple(data["sets"].get(name, ())) for name in SET_NAMES}
    for name, members in data["sets"].items():
        sets.setdefault(name, tuple(members))
    return Library(root=root, instances=instances, sets=sets)
