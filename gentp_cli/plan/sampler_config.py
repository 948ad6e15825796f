"""The sampler's settings, in a module light enough for the CLI to import at start-up."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class SamplerConfig:
    """How Alg. 1 turns a node into candidates."""

    max_pixels: int = 48
    """Parameters evaluated per (skill, target): mask cells (Ours, a stride over them) or sampled points (DAF)."""
    threshold: float = 0.5
    """Predicted-mask probability above which a skill-effect cell is a candidate pixel (Ours)."""
    pixelwise: bool = False
    """Keep every evaluated parameter instead of the best one per predicted symbolic state."""
    chunk: int = 2048
    """Rows per forward pass (bounds memory)."""
    observed_masks: bool = True
    """Ours: take a target's candidate cells from the observed segmentation where it still holds --
    every name at the search's root (the frame being planned from), fixtures at every depth (they
    never move), an object whose predicted mask is centred within ``snap`` cells of where it was
    observed (the model says it has not moved) -- instead of the predicted mask f_seg; cells wholly
    inside the mask first, so that a pixel does not land on the neighbour of a small object or on a
    container's rim. A model without f_seg (Ours w.o. seg) never gets them: its candidates are the
    whole map, as in the paper."""
    occlusion: bool = False
    """Ours, with the observed masks: leave out of an unmoved object's observed cells those under the
    predicted mask of an object the node has moved and does not hold (B placed on A: a pick at A's
    observed pixel, now under B, grasps B). When every cell is covered all are kept. Off by default."""
    snap: float = 2.0
    """Map cells (see ``observed_masks``) within which a predicted mask's centre counts as unmoved."""
    pixel_choice: str = "region"
    """Which parameter stands for a predicted state: "confidence" (the paper: the most confident),
    "central" (the one nearest the middle of those predicting that state, see plan/sampler.py) or
    "region" (the one nearest the middle of the patch, linked in 3D, holding the most confident;
    plan/regions.py)."""
    goal_central: bool = True
    """With ``pixel_choice`` "central" or "region": of a (skill, target)'s candidates whose predicted state satisfies
    the goal, keep one, at the pixel nearest the middle of all of them, instead of one per predicted
    state. A goal state is terminal, so atoms beyond the goal only split its pixels into regions
    (e.g. ``Cooked(A)`` predicted at a stove's rim), and the most confident region's middle can lie
    at an edge where the object falls off."""
    static_fixtures: bool = True
    """Hold every atom between two fixtures (e.g. OnTop(sink, counter)) at its value in the observed
    state: no skill moves a fixture, so a predicted change there is model noise that would only split
    one state into several search nodes."""
    invariants: bool = True
    """Decode each predicted state as the most likely one satisfying the physical invariants of the
    predicates (one name held, a held name resting on nothing, no two names on each other, at most
    two supports and one fixture under an object; plan/invariants.py) instead of atom by atom: a
    model far from its data predicts states no scene can be in (the paper's search keeps them)."""
    preconditions: bool = True
    """Do not evaluate a (skill, target) that the model's own exploration data says never succeeds
    with the node's predicted hand -- nothing held, the target held, another name held -- e.g. a
    pick while holding something (plan/preconditions.py; off when that data is not on disk)."""
    effects: bool = False
    """Decode each atom that the model's exploration data never saw the expanded (skill, target)
    change as in the parent node (plan/effects.py; off when that data is not on disk), e.g. no
    Cooked(food) after placing the food in a bowl when only places on the pan ever cooked it."""
    frame: bool = True
    """Frame axioms: decode each atom none of whose names is the expanded target or a name the node
    holds as in the parent node, for the skills and predicates whose such atoms the model's
    exploration data saw change in at most 1% of steps (plan/frame.py; off when that data is not on
    disk), e.g. B stays in the sink while A is placed on the stove (the model alone often predicts B
    back on the stove, and the search then finds its plans through that noise)."""
    target_frame: bool = False
    """Target frame (with ``frame``): decode the expanded target's own unary atoms (Cooked, Soaked, ...)
    as in the parent node, when the target is not held there, for the skills and predicates whose
    such atoms the model's exploration data saw change in at most 1% of steps (plan/frame.py), e.g.
    a pick does not uncook the food it picks (the model alone predicts it does: the held food hides
    under the hand and the next frame is read raw)."""
    target_pairs: bool = False
    """Target-pair frame (with ``frame``): decode a relation (OnTop, Inside) between the expanded
    target, when not held, and a name neither held nor on or in a held name, as in the parent node,
    for the skills, predicates, sides and values the model's exploration data saw change in at most
    1% of such relations (plan/frame.py), e.g. placing in the microwave while holding A does not put
    the towel lying in the sink into the microwave (the model alone can predict it does)."""
    held_pairs: bool = False
    """Held-pair frame (with ``frame``): decode a relation between a held name and a name apart from
    the expanded target (not it, not what it rests on or in, not carried) as in the parent node, for
    the skills, predicates, sides and values the model's exploration data saw change in at most 1%
    of such relations (plan/frame.py), e.g. placing A on B in the sink does not put A on the stove."""
    hand_state: bool = False
    """At the root, rule out every ``InHand`` atom when the robot's grasp state says the gripper holds
    nothing (plan/hand.py): the robot knows that much of its own state, whatever the representation
    reads off the image. The decoded atoms stay while it holds something. Off by default."""
    hand_full: bool = False
    """At the root, while the grasp state says the gripper holds something and the representation reads
    nothing held (the held object hides under the hand), read the role it finds most likely held as
    held (plan/hand.py), so that the preconditions rule out a pick ("already holding"). Off by default."""
