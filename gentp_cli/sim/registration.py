"""Register one ManiSkill env id per task spec file."""

from __future__ import annotations

from mani_skill.utils.registration import REGISTERED_ENVS, register_env

from ..errors import UserError
from .spec import list_specs, load_spec


def register_all() -> list[str]:
    """Register (idempotently) every valid spec in ``tasks/``; returns the env ids.

    A malformed spec is skipped here (importing the package must not fail because of one
    file); using that task reports the problem through :func:`load_spec`.
    """
    from .kitchen_env import KitchenEnv
    ids = []
    for name, path in list_specs().items():
        try:
            spec = load_spec(path)
        except UserError:
            continue
        if spec.env_id not in REGISTERED_ENVS:
            register_env(spec.env_id, max_episode_steps=2000, spec=str(path))(type(
                f"KitchenEnv_{name}", (KitchenEnv,), {}))
        ids.append(spec.env_id)
    return ids
