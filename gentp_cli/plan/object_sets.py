"""Which object instances an episode of ``gentp plan`` / ``gentp eval`` fills its roles with.

``--objects`` names a set of the object library (``seen``, ``unseen1`` ...) or ``explored``: the
instances of the model's own exploration data, each in the role it had there (beyond the paper's
column names, perhaps its meaning: the paper's experience data used 1 food, 2 household objects and
1 bowl of the Seen set, and its models trained without pretraining keep Seen success (0.68 on
Rearrangement) and collapse on Unseen, which fits a Seen test on the explored instances rather than
on all of the Seen set's, most of which such a model never saw).
"""

from __future__ import annotations

import json
from typing import TYPE_CHECKING

from ..errors import UserError

if TYPE_CHECKING:
    from .planner import LoadedModel

#: The object set that means "the instances of the model's exploration data".
EXPLORED = "explored"


def check_object_set(name: str) -> None:
    """UserError naming the valid sets when ``name`` is neither a library set nor ``explored``."""
    if name == EXPLORED:
        return
    from ..objects.manifest import load_library
    sets = load_library().sets
    if name not in sets:
        raise UserError(f"unknown object set {name!r}: valid sets are {', '.join(sets)}, {EXPLORED} "
                        f"(the instances of the model's exploration data)")


def explored_instances(lm: LoadedModel) -> str | list[str]:
    """The instance names the model's exploration data was collected with (in its roles' order), or
    the object set its trajectories drew them from (``gen-data explore --object-set``); UserError
    when that data is not on disk or does not name them."""
    if lm.data_root is None:
        raise UserError(f"--objects {EXPLORED} needs the exploration data of {lm.path} on disk, unchanged "
                        f"since training (its config names {(lm.config.get('data') or {}).get('root')})")
    try:
        config = json.loads((lm.data_root / "manifest.json").read_text()).get("config") or {}
    except (OSError, ValueError) as e:
        raise UserError(f"cannot read {lm.data_root / 'manifest.json'}: {e}") from None
    if config.get("object_set"):
        return str(config["object_set"])
    names = config.get("objects")
    if not names or not isinstance(names, list):
        raise UserError(f"the exploration data {lm.data_root} does not name its object instances; "
                        f"--objects {EXPLORED} cannot be used with {lm.path}")
    return [str(n) for n in names]


def episode_objects(name: str, lm: LoadedModel) -> str | list[str]:
    """What the task's env takes as ``objects`` for the set ``name`` planned with ``lm``: the set's
    name, or for ``explored`` the model's exploration instances (or the set they were drawn from)."""
    check_object_set(name)
    return explored_instances(lm) if name == EXPLORED else name
