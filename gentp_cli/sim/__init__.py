"""The simulated kitchen: ManiSkill env per task spec, camera, state, effects and skills.

Importing this package is cheap (reading a spec must not load ManiSkill and torch, a 6 s start
for every CLI check of a task name). The env ids, one per spec file in ``tasks/`` (e.g.
``GenTP-Cooking-v0``), are registered by :func:`gentp_cli.sim.registration.register_all`, which
:func:`gentp_cli.sim.oracle_bench.make_env` calls; call it yourself before ``gymnasium.make``.
"""
