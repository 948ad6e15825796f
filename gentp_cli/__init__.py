"""gentp: generalizable task planning through representation pretraining, on SAPIEN/ManiSkill3."""

__version__ = "0.1.0"
