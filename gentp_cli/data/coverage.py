"""Where the pretraining scenes put objects on the counter, and task specs that start one elsewhere.

The representation is pretrained on random scenes (data/scenes.py) whose counter placements lie in
:data:`COUNTER_REGION`; an object a task starts outside it (say, at the bottom edge of the view,
beside the hand's home pose) is a pose the representation has never seen, and it may read it as
standing on the nearest fixture. :func:`coverage_warnings` names every such start placement, so
that ``gentp plan`` and ``gentp eval`` say so instead of failing silently.
"""

from __future__ import annotations

from ..sim.spec import TaskSpec

COUNTER_REGION = ((-0.32, 0.30), (-0.50, 0.50))   # world xy the camera sees (clear of the hand)


def _extent(at: float, region: tuple[float, float]) -> tuple[float, float]:
    return at + region[0], at + region[1]


def coverage_warnings(spec: TaskSpec) -> list[str]:
    """One line per start placement on the counter whose jitter region leaves :data:`COUNTER_REGION`."""
    out = []
    for lay in spec.layouts:
        for role, pl in lay.place.items():
            if pl.on != "counter":
                continue
            at = pl.at or (0.0, 0.0)
            xs, ys = _extent(at[0], pl.region[0]), _extent(at[1], pl.region[1])
            (xlo, xhi), (ylo, yhi) = COUNTER_REGION
            if xs[0] < xlo or xs[1] > xhi or ys[0] < ylo or ys[1] > yhi:
                out.append(f"{spec.name} layout {lay.name}: {role} starts on the counter at x {xs[0]:.2f}..{xs[1]:.2f}, "
                           f"y {ys[0]:.2f}..{ys[1]:.2f}, outside the pretraining scenes' counter region "
                           f"(x {xlo:.2f}..{xhi:.2f}, y {ylo:.2f}..{yhi:.2f}): the representation has never "
                           f"seen an object there")
    return out
