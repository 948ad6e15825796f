"""Per-kind colour palettes, jittered per instance.

The simulator recolours cooked food to a brown close to :data:`COOKED_BROWN` and soaked towels
to a dark blue, so raw food palettes keep clear of that brown and towels stay light.
"""

from __future__ import annotations

import numpy as np

COOKED_BROWN = (0.35, 0.2, 0.08)
SOAKED_BLUE = (0.05, 0.1, 0.35)
# Smallest allowed RGB distance between an uncooked food colour and the cooked brown.
MIN_DISTANCE_FROM_COOKED = 0.25

PALETTES: dict[str, tuple[tuple[float, float, float], ...]] = {
    # food
    "apple": ((0.80, 0.08, 0.10), (0.55, 0.80, 0.20), (0.92, 0.78, 0.20), (0.70, 0.10, 0.20)),
    "orange": ((1.00, 0.55, 0.05), (0.98, 0.65, 0.15)),
    "banana": ((0.98, 0.86, 0.25), (0.90, 0.90, 0.35)),
    "carrot": ((0.98, 0.45, 0.05), (0.95, 0.55, 0.10)),
    "bread": ((0.95, 0.80, 0.50), (0.92, 0.74, 0.45)),
    "baguette": ((0.96, 0.82, 0.52), (0.93, 0.76, 0.46)),
    "steak": ((0.78, 0.15, 0.18), (0.70, 0.12, 0.15)),
    "sausage": ((0.92, 0.52, 0.50), (0.88, 0.45, 0.42)),
    "drumstick": ((0.96, 0.76, 0.66), (0.94, 0.70, 0.62)),
    "egg": ((0.97, 0.95, 0.88), (0.95, 0.86, 0.72)),
    "cheese": ((1.00, 0.85, 0.30), (0.98, 0.92, 0.55)),
    "tomato": ((0.90, 0.12, 0.08), (0.95, 0.25, 0.10)),
    "potato": ((0.88, 0.76, 0.52), (0.85, 0.72, 0.50)),
    # household
    "mug": ((0.95, 0.95, 0.95), (0.20, 0.45, 0.80), (0.85, 0.25, 0.25), (0.30, 0.65, 0.40)),
    "can": ((0.75, 0.75, 0.78), (0.85, 0.10, 0.10), (0.15, 0.35, 0.75), (0.20, 0.60, 0.30)),
    "box": ((0.90, 0.80, 0.30), (0.40, 0.70, 0.90), (0.85, 0.40, 0.60), (0.60, 0.85, 0.50)),
    "bottle": ((0.30, 0.60, 0.85), (0.25, 0.70, 0.45), (0.90, 0.90, 0.92)),
    "cup": ((0.96, 0.94, 0.90), (0.60, 0.30, 0.70), (0.95, 0.60, 0.20)),
    "jar": ((0.80, 0.88, 0.85), (0.90, 0.85, 0.70), (0.70, 0.80, 0.95)),
    # containers and the shared towel and pan
    "bowl": ((0.95, 0.95, 0.93), (0.55, 0.75, 0.90), (0.60, 0.80, 0.60), (0.90, 0.70, 0.55),
             (0.85, 0.55, 0.55), (0.95, 0.88, 0.60), (0.75, 0.70, 0.85)),
    "towel": ((0.96, 0.96, 0.94), (0.92, 0.88, 0.80), (0.85, 0.92, 0.96)),
    "pan": ((0.22, 0.22, 0.24),),
}


def pick_color(kind: str, index: int, rng: np.random.Generator,
               jitter: float = 0.04) -> tuple[float, float, float, float]:
    """An opaque RGBA colour: the ``index``-th entry of ``kind``'s palette (cycling), jittered per channel."""
    palette = PALETTES[kind]
    base = np.asarray(palette[index % len(palette)], dtype=np.float64)
    rgb = np.clip(base + rng.uniform(-jitter, jitter, size=3), 0.0, 1.0)
    return (round(float(rgb[0]), 4), round(float(rgb[1]), 4), round(float(rgb[2]), 4), 1.0)


def distance_to_cooked(color: tuple[float, ...]) -> float:
    """Euclidean RGB distance from ``color`` to the simulator's cooked brown."""
    return float(np.linalg.norm(np.asarray(color[:3]) - np.asarray(COOKED_BROWN)))
