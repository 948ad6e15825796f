"""Which procedural instances exist, their seeds, their splits, and how heavy they are.

Splits follow the paper: Seen = 20 food, 13 household, 15 bowls; the remaining 7 food,
5 household and 5 bowls are Unseen, partitioned into ``unseen1``-``unseen3``. Every unseen
instance is the last instance of a kind that also has seen instances, so the unseen sets test
category-level generalisation (new shapes of known kinds). Towels and the pan are ``shared``.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

CATEGORIES = ("food", "household", "bowl", "towel", "pan")
SET_NAMES = ("seen", "unseen1", "unseen2", "unseen3")
SHARED = "shared"
SPLITS = SET_NAMES + (SHARED,)

# (kind, count) per category; instance names are <category>_<kind>_<NN> (bowls: bowl_<NN>).
FOOD_KINDS = (("apple", 3), ("orange", 2), ("banana", 2), ("carrot", 2), ("bread", 2), ("baguette", 2),
              ("steak", 2), ("sausage", 2), ("drumstick", 2), ("egg", 2), ("cheese", 2), ("tomato", 2),
              ("potato", 2))
HOUSEHOLD_KINDS = (("mug", 3), ("can", 3), ("box", 3), ("bottle", 3), ("cup", 3), ("jar", 3))
N_BOWLS, N_TOWELS, N_PANS = 20, 2, 1

UNSEEN: dict[str, str] = {
    "food_apple_02": "unseen1", "food_banana_01": "unseen1", "food_steak_01": "unseen1",
    "food_carrot_01": "unseen2", "food_egg_01": "unseen2",
    "food_tomato_01": "unseen3", "food_cheese_01": "unseen3",
    "household_mug_02": "unseen1", "household_can_02": "unseen1",
    "household_bottle_02": "unseen2", "household_cup_02": "unseen2",
    "household_box_02": "unseen3",
    "bowl_15": "unseen1", "bowl_16": "unseen1", "bowl_17": "unseen2", "bowl_18": "unseen2",
    "bowl_19": "unseen3",
}

# Effective densities (kg/m^3 of the closed mesh volume) and per-category mass clamps (kg).
DENSITY = {"apple": 800, "orange": 850, "tomato": 950, "potato": 1050, "banana": 900, "carrot": 1000,
           "sausage": 1000, "baguette": 250, "drumstick": 1050, "egg": 1030, "cheese": 1100, "steak": 1050,
           "bread": 250, "mug": 2000, "cup": 1200, "can": 700, "box": 450, "bottle": 600, "jar": 800,
           "bowl": 2000, "towel": 300, "pan": 2700}
CATEGORY_DENSITY = {"food": 900, "household": 600, "bowl": 2000, "towel": 300, "pan": 2700}
MASS_RANGE = {"food": (0.03, 0.30), "household": (0.05, 0.40), "bowl": (0.10, 0.40),
              "towel": (0.05, 0.15), "pan": (0.45, 0.55)}


@dataclass(frozen=True)
class Spec:
    """One procedural instance to generate."""

    name: str
    category: str
    kind: str
    split: str
    index: int = 0  # position among the instances of its kind

    @property
    def seed(self) -> int:
        """A stable per-instance seed derived from the name (independent of list order)."""
        return zlib.crc32(self.name.encode("utf-8"))

    @property
    def source(self) -> str:
        """The manifest's ``source`` string for this instance."""
        return f"procedural:{self.kind}(seed={self.seed})"


def _specs(category: str, kinds: tuple[tuple[str, int], ...]) -> list[Spec]:
    """Specs for every instance of the given kinds, with their splits."""
    out = []
    for kind, count in kinds:
        for i in range(count):
            name = f"{category}_{kind}_{i:02d}"
            out.append(Spec(name, category, kind, UNSEEN.get(name, "seen"), i))
    return out


def catalog() -> list[Spec]:
    """Every procedural instance, in manifest order."""
    specs = _specs("food", FOOD_KINDS) + _specs("household", HOUSEHOLD_KINDS)
    specs += [Spec(f"bowl_{i:02d}", "bowl", "bowl", UNSEEN.get(f"bowl_{i:02d}", "seen"), i) for i in range(N_BOWLS)]
    specs += [Spec(f"towel_{i}", "towel", "towel", SHARED, i) for i in range(N_TOWELS)]
    specs += [Spec(f"pan_{i}", "pan", "pan", SHARED, i) for i in range(N_PANS)]
    return specs


def mass_for(category: str, kind: str | None, volume: float) -> float:
    """Mass (kg) from volume (m^3) and the kind's density, clamped to the category's range."""
    density = DENSITY.get(kind or "", CATEGORY_DENSITY[category])
    lo, hi = MASS_RANGE[category]
    return round(min(max(abs(volume) * density, lo), hi), 4)
