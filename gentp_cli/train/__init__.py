"""Training of the learned models: configs and presets, data tensors, losses, metrics,
checkpoints with resume, and the two loops (``run_pretrain``, ``run_transition``)."""
