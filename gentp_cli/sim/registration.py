"""Register one ManiSkill env id per task spec file."""

from __future__ import annotations

from mani_skill.utils.registration import REGISTERED_ENVS, register_env

from .spec import list_specs, load_spec


def register_all() -> list[str]:
    """Register (idempotently) every spec in ``tasks/``; returns the env ids."""
    from .kitchen_env import KitchenEnv
    ids = []
    for name, path in list_specs().items():
        spec = load_spec(path)
        if spec.env_id not in REGISTERED_ENVS:
            register_env(spec.env_id, max_episode_steps=2000, spec=str(path))(type(
                f"KitchenEnv_{name}", (KitchenEnv,), {}))
        ids.append(spec.env_id)
    return ids
