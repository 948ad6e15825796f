"""``--hand-state``: the root's ``InHand`` atoms from the robot's own grasp state.

The robot knows whether its gripper closed on something (the confirmed grasp that welds an object
to the hand, sim/grasp.py) -- not what it holds. When it holds nothing, no ``InHand`` atom can be
true, whatever the representation reads off the image: a model that misreads the towel lying on the
counter as held (rep-hybrid seed 1 on 25 of 30 Rearrangement start frames, RESULTS.extra.md,
forty-seventh session) would otherwise only ever place. While it holds something the decoded atoms
stay (the state says that one is held, not which); with ``--hand-full`` a frame read as nothing held
while the gripper holds something gets the role it most likely holds (:func:`with_held_object`).
Beyond the paper; off by default."""

from __future__ import annotations

import torch

from ..symbols import UNARY

#: The logit an atom the hand state rules out gets (sigmoid ~1e-9: certain, finite for confidences).
RULED_OUT = -20.0


def grasp_state(env) -> bool | None:
    """Does the robot's gripper hold something now (None for an env that does not say)?"""
    return env.held is not None if hasattr(env, "held") else None


def inhand_columns(n: int) -> torch.Tensor:
    """The (n,) positions of ``InHand(x)`` for each of ``n`` names in a flattened atom vector
    (plan/symbolic.py: ``flatten`` puts name i's unary atoms at i * U ... i * U + U - 1)."""
    return torch.arange(n) * len(UNARY) + UNARY.index("InHand")


def with_hand_state(logits: torch.Tensor, n: int, holding: bool | None) -> torch.Tensor:
    """logits (B, A) over ``n`` names -> a copy whose ``InHand`` atoms are ruled out when
    ``holding`` is False (the gripper holds nothing); unchanged when it is True or unknown (None)."""
    if holding is not False:
        return logits
    out = logits.clone()
    out[:, inhand_columns(n)] = RULED_OUT
    return out


def with_held_object(logits: torch.Tensor, n: int, holding: bool | None, n_roles: int | None = None) -> torch.Tensor:
    """logits (B, A) over ``n`` names -> a copy in which, while the gripper holds something
    (``holding`` True) and a row reads no name as held, the role (of the first ``n_roles`` names;
    all ``n`` when None) it finds most likely held is read as held (``-RULED_OUT``): the grasp state
    says that something is held, the image which (``--hand-full``). Unchanged otherwise.

    A held object hides under the hand: after a place the simulator refused ("blocked"), the
    Cleaning model reads the frame with the towel still in the gripper as nothing held, and the
    retry's search begins with "pick towel" ("already holding"): 42 of Ours' 90 Cleaning trials
    (RESULTS.extra.md, fiftieth session)."""
    if holding is not True:
        return logits
    cols = inhand_columns(n)[: n if n_roles is None else n_roles]
    inhand = logits[:, cols]
    none_held = (inhand <= 0).all(dim=1)
    if not none_held.any():
        return logits
    out = logits.clone()
    rows = none_held.nonzero()[:, 0]
    out[rows, cols[inhand[rows].argmax(dim=1)]] = -RULED_OUT
    return out
