"""Typed, frozen configs of every stage, with the presets ``debug``, ``small`` and ``paper``.

Each field's docstring (the string literal under it) is its ``--help`` text: :func:`field_docs`
reads them, and the CLI turns every field into an option. A resolved config is saved beside
every artifact (``to_dict``) and read back with ``from_dict``.

Sections: shared helpers, then one section per pipeline stage (data, ...). Later stages add
their own section below.
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import textwrap
import typing
from dataclasses import dataclass, fields, replace
from functools import lru_cache
from typing import Any

from .errors import UserError

PRESETS = ("debug", "small", "paper")
#: How exploration draws the skill of each step (ExploreDataConfig.skill_choice).
SKILL_CHOICES = ("uniform", "thompson")
#: How exploration draws the target of each step (ExploreDataConfig.target_choice).
TARGET_CHOICES = ("uniform", "success")


# ------------------------------------------------------------------------------------- helpers
@lru_cache(maxsize=None)
def field_docs(cls: type) -> dict[str, str]:
    """Field name -> the docstring written under it in the class body (one line)."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    body = tree.body[0].body  # type: ignore[attr-defined]
    docs: dict[str, str] = {}
    for prev, node in zip(body, body[1:]):
        if (isinstance(prev, ast.AnnAssign) and isinstance(prev.target, ast.Name)
                and isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant)
                and isinstance(node.value.value, str)):
            docs[prev.target.id] = " ".join(node.value.value.split())
    return docs


def field_types(cls: type) -> dict[str, Any]:
    """Field name -> resolved type annotation."""
    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in fields(cls)}


def _coerce(value: Any, tp: Any, name: str) -> Any:
    """``value`` (from JSON, TOML or the command line) as type ``tp``; UserError when impossible."""
    origin, given = typing.get_origin(tp), value
    try:
        if origin is tuple:
            args = typing.get_args(tp)
            if isinstance(value, str):
                value = [v.strip() for v in value.split(",") if v.strip()]
            items = list(value)
            if len(args) == 2 and args[1] is Ellipsis:
                return tuple(_coerce(v, args[0], name) for v in items)
            if len(items) != len(args):
                raise ValueError(f"needs {len(args)} values")
            return tuple(_coerce(v, a, name) for v, a in zip(items, args))
        if tp is bool:
            if isinstance(value, str):
                return value.strip().lower() in ("1", "true", "yes", "on")
            return bool(value)
        if tp is int and isinstance(value, float) and not value.is_integer():
            raise ValueError("not an integer")
        return tp(value)
    except (TypeError, ValueError) as e:
        kind = str(tp).replace("typing.", "") if origin else getattr(tp, "__name__", tp)
        raise UserError(f"--{name.replace('_', '-')} (config field {name}) = {given!r} is not a valid {kind} ({e})") \
            from None


class ConfigMixin:
    """``to_dict`` / ``from_dict`` / ``with_overrides`` for a frozen config dataclass."""

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able dict (tuples become lists)."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(self).items()}

    @classmethod
    def from_dict(cls, data: dict[str, Any]):
        """Build from a dict (as saved by :meth:`to_dict`); UserError naming unknown fields."""
        types = field_types(cls)
        unknown = sorted(set(data) - set(types))
        if unknown:
            raise UserError(f"unknown {cls.__name__} field(s) {', '.join(unknown)}; valid: {', '.join(types)}")
        return cls(**{k: _coerce(v, types[k], k) for k, v in data.items()})

    def with_overrides(self, **overrides: Any):
        """A copy with the given fields replaced (``None`` values are ignored)."""
        types = field_types(type(self))
        given = {k: _coerce(v, types[k], k) for k, v in overrides.items() if v is not None}
        return replace(self, **given)


def preset(table: dict[str, Any], name: str, what: str):
    """The preset ``name`` of ``table``; UserError listing the valid presets."""
    if name not in table:
        raise UserError(f"unknown {what} preset '{name}'; valid: {', '.join(table)}")
    return table[name]


def check_positive(cfg: Any, names: tuple[str, ...]) -> None:
    """UserError unless every named integer field is at least 1."""
    for n in names:
        v = getattr(cfg, n)
        if v < 1:
            raise UserError(f"--{n.replace('_', '-')} must be at least 1 (got {v})")


MAX_HELD_TILT = 1.5     # rad: past this the hand would point sideways-up at the home pose


def check_held_tilt(value: float) -> None:
    """UserError for a --held-tilt the hand cannot take at the home pose."""
    if not abs(value) <= MAX_HELD_TILT:
        raise UserError(f"--held-tilt must lie in [-{MAX_HELD_TILT}, {MAX_HELD_TILT}] radians (got {value}); "
                        f"0 keeps the hand pointing down")


def check_fraction(cfg: Any, names: tuple[str, ...]) -> None:
    """UserError unless every named field lies in [0, 1]."""
    for n in names:
        v = getattr(cfg, n)
        if not 0.0 <= v <= 1.0:
            raise UserError(f"--{n.replace('_', '-')} must lie in [0, 1] (got {v})")


# ---------------------------------------------------------------------------------- data stage
@dataclass(frozen=True)
class PretrainDataConfig(ConfigMixin):
    """`gentp gen-data pretrain`: random static scenes for representation pretraining (Sec. IV-D)."""

    train_frames: int = 24
    """Frames in the training split."""
    val_frames: int = 8
    """Frames in the validation split (0 for none; a held-out run may use --train-frames 0)."""
    shard_size: int = 8
    """Frames per HDF5 shard (a multiple of --frames-per-scene); the unit of resume and of --workers."""
    seed: int = 0
    """Seed of the whole dataset; shard i draws only from (seed, split, i)."""
    objects: str = "seen"
    """Object set the scenes draw instances from (seen, unseen1, unseen2, unseen3)."""
    objects_per_scene: tuple[int, int] = (3, 6)
    """Movable objects per scene, 'lo,hi' inclusive (plus the five fixtures)."""
    frames_per_scene: int = 4
    """Frames per drawn instance set, each with a fresh placement and states (a rebuild costs ~0.7 s)."""
    image_size: int = 128
    """Camera resolution (square)."""
    p_container: float = 0.4
    """Chance that an object goes into a bowl or the pan of its scene (when one is there and it fits)."""
    p_stack: float = 0.12
    """Chance that an object is stacked on another object (a towel, box, ...) instead."""
    p_roof: float = 0.5
    """Chance that an object going to a fixture with a roof over its cavity (the microwave) goes on
    the roof, not inside: exploration places objects there (314 of the small Rearrangement data's
    object-microwave states, OnTop and not Inside) and a representation pretrained without any (3 of
    12,668 pairs) read 25 of 41 such places as Inside and 12 as on nothing (thirty-ninth session)."""
    p_state: float = 0.5
    """Chance that a food is Cooked and that a towel is Soaked."""
    p_in_hand: float = 0.15
    """Chance that the robot picks one object (the real pick skill) before the frame is rendered."""
    pick_categories: tuple[str, ...] = ("food", "household", "towel", "bowl", "pan")
    """Categories that pick may take (a held food, household object or towel hides under a hand
    pointing down unless --held-tilt turns it; a held bowl or pan shows: exploration picks both, so
    pretraining must show them held)."""
    held_tilt: float = 0.0
    """Radians the hand turns about the world x axis at the home pose while it holds an object that
    would hide under it (not a bowl or pan, carrying nothing), so that the frame shows it (0: the hand
    always points down, as before; 1.2 shows about 94% of a held food). Exploration data, the
    representation and planning must use the same value: training and planning read it off the data."""

    def validate(self) -> "PretrainDataConfig":
        """UserError for counts below zero, an empty dataset or inconsistent sizes."""
        for n in ("train_frames", "val_frames"):
            if getattr(self, n) < 0:
                raise UserError(f"--{n.replace('_', '-')} must be 0 or more (got {getattr(self, n)})")
        if self.train_frames + self.val_frames == 0:
            raise UserError("--train-frames and --val-frames are both 0: nothing to generate; give at least one frame")
        check_positive(self, ("shard_size", "frames_per_scene", "image_size"))
        lo, hi = self.objects_per_scene
        if not 1 <= lo <= hi <= 10:
            raise UserError(f"--objects-per-scene must be 'lo,hi' with 1 <= lo <= hi <= 10 (got {lo},{hi})")
        if self.shard_size % self.frames_per_scene:
            raise UserError(f"--shard-size ({self.shard_size}) must be a multiple of --frames-per-scene "
                            f"({self.frames_per_scene})")
        check_fraction(self, ("p_container", "p_stack", "p_roof", "p_state", "p_in_hand"))
        _check_pick_categories(self.pick_categories)
        check_held_tilt(self.held_tilt)
        if self.p_container + self.p_stack > 1.0:
            raise UserError(f"--p-container + --p-stack must be at most 1 (got {self.p_container + self.p_stack})")
        return self


def _check_pick_categories(cats: tuple[str, ...]) -> None:
    """UserError for an empty, repeated or unknown category of --pick-categories."""
    from .sim.spec import ROLE_CATEGORIES
    bad = [c for c in cats if c not in ROLE_CATEGORIES]
    if bad or not cats or len(set(cats)) != len(cats):
        raise UserError(f"--pick-categories must name distinct categories of {', '.join(ROLE_CATEGORIES)} "
                        f"(got {','.join(cats) or 'nothing'})")


@dataclass(frozen=True)
class ExploreDataConfig(ConfigMixin):
    """`gentp gen-data explore`: random skill exploration for the transition model (Sec. IV-D)."""

    task: str = "rearrangement"
    """Task spec whose environment is explored (rearrangement, cleaning, cooking)."""
    trajectories: int = 4
    """Trajectories per layout (the per-layout count of the sample-efficiency figure)."""
    steps: int = 5
    """Skills per trajectory (each step stores the observation before and after)."""
    shard_size: int = 2
    """Trajectories per HDF5 shard; the unit of resume and of --workers."""
    seed: int = 0
    """Seed of the whole dataset; trajectory i draws only from (seed, i)."""
    layouts: tuple[str, ...] = ()
    """Layouts to explore, by name or 1-based number, e.g. '1,2,3' (empty: all of the task's)."""
    objects: tuple[str, ...] = ()
    """Instance names that fill the task's roles (empty: the paper's small Seen subset for the task)."""
    object_set: str = ""
    """An object set of the library (e.g. seen) that every trajectory draws its instances from, by its
    own seed, instead of the same --objects in all of them (beyond the paper, whose experience data
    holds 1 food, 2 household objects and 1 bowl: a transition model that saw one food cook may not
    know what cooking does to another; empty: --objects)."""
    image_size: int = 128
    """Camera resolution (square)."""
    floor_share: float = 0.0
    """Share of place and pour pixels drawn from the lowest visible surface of a target deeper than
    5 cm (its mask pixels within 3 cm of the lowest one, by depth) instead of the whole mask. Seen from above, a
    container's floor -- a sink's basin, a bowl's bottom, the microwave's cavity -- is a small part
    of its mask, and uniform pixels almost never put anything inside (0: uniform, the paper)."""
    skill_choice: str = "uniform"
    """How the skill of each step is drawn: uniform (the paper; never the same twice in a row) or
    thompson (Thompson sampling of each skill's success so far in the current symbolic context --
    the set of predicates that hold -- counted over the trajectories of one shard: place and pour
    follow a pick and seldom an empty hand, a failed pick is retried)."""
    target_choice: str = "uniform"
    """How the target of each step is drawn: uniform among the task's names (the paper) or success
    (in proportion to the drawn skill's success rate at each target so far in the current symbolic
    context, counted over the trajectories of one shard: a pick seldom aims at a fixture)."""
    held_tilt: float = 0.0
    """Radians the hand turns about the world x axis at the home pose while it holds an object that
    would hide under it (gen-data pretrain --held-tilt; 0: always pointing down, as before)."""
    start_flags: float = 0.0
    """Probability that a trajectory starts with an object's state flag already on, drawn for every
    role whose category the kitchen's rules can change (food: Cooked, towel: Soaked; sim/effects.py).
    A flag the rules set only late in a route is otherwise almost never seen with the skills that
    follow it: in the small Rearrangement data the towel, once soaked, is placed 16 times (0: every
    trajectory starts from the task's own start state, the paper)."""

    def validate(self) -> "ExploreDataConfig":
        """UserError for counts below one, a share outside [0, 1] or an unknown skill or target choice."""
        check_positive(self, ("trajectories", "steps", "shard_size", "image_size"))
        for name in ("floor_share", "start_flags"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise UserError(f"--{name.replace('_', '-')} must lie in [0, 1] (got {getattr(self, name)})")
        if self.skill_choice not in SKILL_CHOICES:
            raise UserError(f"unknown --skill-choice '{self.skill_choice}'; valid: {', '.join(SKILL_CHOICES)}")
        if self.target_choice not in TARGET_CHOICES:
            raise UserError(f"unknown --target-choice '{self.target_choice}'; valid: {', '.join(TARGET_CHOICES)}")
        check_held_tilt(self.held_tilt)
        if self.object_set and self.objects:
            raise UserError(f"give --objects or --object-set, not both (got --objects {','.join(self.objects)} "
                            f"and --object-set {self.object_set})")
        return self


PRETRAIN_PRESETS: dict[str, PretrainDataConfig] = {
    "debug": PretrainDataConfig(),
    "small": PretrainDataConfig(train_frames=1500, val_frames=300, shard_size=100, p_in_hand=0.35),
    "paper": PretrainDataConfig(train_frames=10_000, val_frames=1_000, shard_size=200, p_in_hand=0.35),
}

EXPLORE_PRESETS: dict[str, ExploreDataConfig] = {
    "debug": ExploreDataConfig(),
    "small": ExploreDataConfig(trajectories=300, steps=20, shard_size=5, skill_choice="thompson"),
    "paper": ExploreDataConfig(trajectories=500, steps=20, shard_size=10),
}
