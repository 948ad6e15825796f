"""Which object instances fill a task's roles (no simulator: the CLI checks ``--objects`` with it
before a scene is built)."""

from __future__ import annotations

import numpy as np

from ..errors import UserError
from ..objects.manifest import Instance, Library


def choose_instances(roles: dict[str, str], library: Library, objects: str | list[str],
                     rng: np.random.Generator) -> dict[str, Instance]:
    """Assign an instance to every role.

    ``objects`` is a set name (``seen``, ``unseen1`` ...), drawn from at random without reuse
    while the set has unused instances of the category (a set with fewer instances than roles,
    e.g. unseen3's one household object for Rearrangement's A and B, repeats one), or a list of
    instance names, handed out to the roles of their category in order.
    """
    if isinstance(objects, str):
        chosen, used = {}, set()
        for role, cat in roles.items():
            whole = library.of_set(objects, cat)
            pool = [i for i in whole if i.name not in used] or list(whole)
            if not pool:
                raise UserError(f"object set '{objects}' has no {cat} instances for role '{role}'")
            pick = pool[int(rng.integers(len(pool)))]
            used.add(pick.name)
            chosen[role] = pick
        return chosen
    insts = [library.instance(n) for n in objects]
    chosen = {}
    for role, cat in roles.items():
        match = [i for i in insts if i.category == cat]
        if not match:
            raise UserError(f"no {cat} instance given for role '{role}'; "
                            f"given: {', '.join(n for n in objects)}")
        chosen[role] = match.pop(0)
        insts.remove(chosen[role])
    return chosen
