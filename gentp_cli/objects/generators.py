"""The procedural shape generators, by kind, and the one entry point that runs them.

``generate(kind, seed)`` returns the same :class:`Shape` for the same arguments: each call
builds its own ``numpy.random.Generator`` from the seed (no global random state).
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from . import food, household, shared_objects, vessels
from .shape import Shape

Generator = Callable[[np.random.Generator], Shape]

GENERATORS: dict[str, Generator] = {
    # food
    "apple": food.apple, "orange": food.orange, "tomato": food.tomato, "potato": food.potato,
    "banana": food.banana, "carrot": food.carrot, "sausage": food.sausage, "baguette": food.baguette,
    "drumstick": food.drumstick, "egg": food.egg, "cheese": food.cheese, "steak": food.steak,
    "bread": food.bread,
    # household
    "mug": vessels.mug, "cup": vessels.cup, "can": household.can, "box": household.box,
    "bottle": household.bottle, "jar": household.jar,
    # containers and the shared towel and pan
    "bowl": vessels.bowl, "towel": shared_objects.towel, "pan": shared_objects.pan,
}

# Bump when any generator's output changes, so stale libraries are rebuilt and reported.
GENERATOR_VERSION = "gentp-objects-1"


def shape_rng(seed: int) -> np.random.Generator:
    """The random stream for an instance's geometry."""
    return np.random.default_rng([seed, 0])


def color_rng(seed: int) -> np.random.Generator:
    """The random stream for an instance's colour (separate, so colours never move shapes)."""
    return np.random.default_rng([seed, 1])


def generate(kind: str, seed: int) -> Shape:
    """Run the generator for ``kind`` with the instance ``seed``."""
    return GENERATORS[kind](shape_rng(seed))
