"""What a generator returns: a visual mesh plus the pieces its collision is built from."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import trimesh

COACD = "coacd"
HULL = "hull"


@dataclass(frozen=True)
class Piece:
    """A part of the collision geometry: decomposed with CoACD, or replaced by its convex hull."""

    mesh: trimesh.Trimesh
    method: str  # COACD or HULL


@dataclass(frozen=True)
class Shape:
    """A generated object in its own frame, before it is moved to the bottom-centre convention."""

    visual: trimesh.Trimesh
    pieces: tuple[Piece, ...]
    grasp_point: tuple[float, float, float] | None = field(default=None)

    @property
    def concave(self) -> bool:
        """True when any collision piece needs a convex decomposition."""
        return any(p.method == COACD for p in self.pieces)

    def translated(self, offset: np.ndarray) -> "Shape":
        """The same shape moved by ``offset`` (visual, pieces and grasp point together)."""
        def moved(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
            """A translated copy."""
            out = mesh.copy()
            out.apply_translation(offset)
            return out
        grasp = None if self.grasp_point is None else tuple(
            float(v) for v in np.asarray(self.grasp_point) + offset)
        return Shape(moved(self.visual), tuple(Piece(moved(p.mesh), p.method) for p in self.pieces), grasp)


def convex_shape(mesh: trimesh.Trimesh) -> Shape:
    """A shape whose collision is the single convex hull of its visual mesh."""
    return Shape(mesh, (Piece(mesh, HULL),))


def concave_shape(mesh: trimesh.Trimesh) -> Shape:
    """A shape whose whole visual mesh is decomposed with CoACD."""
    return Shape(mesh, (Piece(mesh, COACD),))
