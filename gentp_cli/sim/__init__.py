"""The simulated kitchen: ManiSkill env per task spec, camera, state, effects and skills.

Importing this package registers one env id per spec file in ``tasks/`` (e.g.
``GenTP-Cooking-v0``), so ``gymnasium.make`` works after ``import gentp_cli.sim``.
"""

from __future__ import annotations

from .registration import register_all

register_all()
