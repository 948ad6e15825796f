"""The ``gentp train`` commands (thin: build configs, call one run_*).

Every field of :class:`~gentp_cli.train.config.ModelConfig` and of the command's training config
is an option whose help is the field's docstring; a given option overrides the ``--preset``.
Register on the main group with :func:`register`; ``python -m gentp_cli.cli_train ...`` runs
``gentp`` with it registered.
"""

from __future__ import annotations

from pathlib import Path

import click

from .cli_data import config_options
from .config import PRESETS
from .train.config import (METHODS, MODEL_PRESETS, PRETRAIN_PRESETS, TRANSITION_PRESETS, ModelConfig,
                           PretrainConfig, TransitionConfig, presets_for)

_MODEL_FIELDS = tuple(f for f in ModelConfig.__dataclass_fields__ if f != "seg")


def _split(fields: dict, cls: type) -> dict:
    return {k: fields.pop(k) for k in list(fields) if k in cls.__dataclass_fields__}


def _common(f):
    for o in reversed([
        click.option("--preset", "preset_name", type=click.Choice(PRESETS), default="debug", show_default=True,
                     help="Size preset: debug (seconds), small (2 CPU cores: 20 min to 3 h a model), paper (GPU)."),
        click.option("--out", type=click.Path(path_type=Path), required=True, help="Checkpoint folder to write."),
        click.option("--resume", is_flag=True, help="Continue a killed run in --out from its last epoch."),
        click.option("--devices", type=int, default=1, show_default=True,
                     help="Data-parallel processes (PyTorch DDP: one GPU each with CUDA, else gloo on the CPU); "
                          "under torchrun the launcher's WORLD_SIZE is used."),
    ]):
        f = o(f)
    return f




@click.group("train")
def train() -> None:
    """Train the representation (pretrain) and the transition models (transition)."""


@train.command("pretrain")
@_common
@click.option("--data", type=click.Path(path_type=Path), required=True, help="Pretraining dataset (gen-data pretrain).")
@click.option("--unseen", type=click.Path(path_type=Path), default=None,
              help="Held-out pretraining dataset of Unseen instances, for validation only.")
@click.option("--no-seg", is_flag=True, help="Train the symbol-only representation (the 'Ours w.o. seg' baseline).")
@config_options(PretrainConfig, PRETRAIN_PRESETS)
@config_options(ModelConfig, MODEL_PRESETS)
def train_pretrain(preset_name, out, resume, devices, data, unseen, no_seg, **fields) -> None:
    """f_enc + f_syb (+ f_seg): predicate cross-entropy + class-balanced mask reconstruction (Sec. III-B)."""
    from .train.distributed import launch
    from .train.pretrain import PretrainRun, run_pretrain
    mc, pc, _ = presets_for(preset_name)
    mfields = _split(fields, ModelConfig)
    mc = mc.with_overrides(**mfields).with_overrides(seg=False if no_seg else None)
    pc = pc.with_overrides(**fields)
    launch(run_pretrain, (mc, pc, PretrainRun(data, out, unseen, preset_name, resume)), devices, pc.device)


@train.command("transition")
@_common
@click.option("--data", type=click.Path(path_type=Path), required=True, help="Exploration dataset (gen-data explore).")
@click.option("--method", type=click.Choice(METHODS), default="ours", show_default=True,
              help="ours, ours-no-pre, ours-no-seg, daf or daf-no-pre.")
@click.option("--rep", type=click.Path(path_type=Path), default=None,
              help="Representation checkpoint (train pretrain; --no-seg for ours-no-seg). The no-pre methods take "
                   "only its architecture (default: the preset's).")
@config_options(TransitionConfig, TRANSITION_PRESETS)
def train_transition(preset_name, out, resume, devices, data, method, rep, **fields) -> None:
    """The spatially-grounded transition model (f_aff + f_trans) or a baseline (Sec. III-C, IV-E)."""
    from .train.distributed import launch
    from .train.transition import TransitionRun, run_transition
    mc, _, tc = presets_for(preset_name)
    tc = tc.with_overrides(**fields)
    launch(run_transition, (mc, tc, TransitionRun(method, data, out, rep, preset_name, resume)), devices, tc.device)


def register(main: click.Group) -> None:
    """Add ``train`` to the ``gentp`` group (idempotent)."""
    main.add_command(train)


if __name__ == "__main__":   # pragma: no cover - until cli.py registers it
    from .cli import run as _run
    from .cli import main as _main
    register(_main)
    _run()
