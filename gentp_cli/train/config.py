"""Typed, frozen configs of ``gentp train pretrain`` and ``gentp train transition``, with presets.

Each field's docstring is its ``--help`` text (read by :func:`gentp_cli.config.field_docs`).
Presets: ``debug`` (seconds, for tests: 32x32 inputs, tiny layers), ``small`` (2 CPU cores: about
20 min (Ours, Rearrangement) to 3 h (w.o. pre, Cooking) a model: 64x64 inputs, a small CNN), ``paper`` (ResNet-18,
128x128 inputs, the paper's 256-d embeddings, for a GPU). Every preset runs the same code.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..config import ConfigMixin, check_positive, preset
from ..errors import UserError

METHODS = ("ours", "ours-no-pre", "ours-no-seg", "daf", "daf-no-pre")
ENCODERS = ("cnn", "resnet18")
DEVICES = ("auto", "cpu", "cuda")


@dataclass(frozen=True)
class ModelConfig(ConfigMixin):
    """Architecture of the representation (f_enc, f_syb, f_seg); saved in every checkpoint."""

    encoder: str = "cnn"
    """Observation encoder f_enc: cnn (a small strided CNN) or resnet18 (written here, no pretrained weights)."""
    input_size: int = 32
    """Side of the object-centric input the model resizes frames to (the camera is 128x128)."""
    width: int = 16
    """Channels of the first encoder stage (doubled at each later stage)."""
    embed_dim: int = 32
    """Size D of an object embedding x_i (the paper: 256)."""
    hidden: int = 64
    """Hidden units of each predicate head of f_syb."""
    use_depth: bool = False
    """Add depth (masked and whole) as two more input channels."""
    seg: bool = True
    """Train f_seg (the hybrid representation); off: the symbol-only 'Ours w.o. seg' representation."""
    max_objects: int = 16
    """Object slots K per frame (objects and fixtures, padded); a dataset with more slots is refused."""
    mask_stats: bool = False
    """Add a linear map of the object's mean colour inside its mask and its mask's size to f_enc's
    embedding (beyond the paper, on in the debug and small presets: the small CNN's pooled features
    lose a small object's colour; Cooked / Soaked F1 0.54 / 0.0 without, 0.88 / 0.78 with)."""
    full_res_colour: bool = False
    """With ``mask_stats``: take the colour and size at the camera's 128x128 with the hard mask
    instead of at ``input_size`` with the downsampled one (beyond the paper, off in every preset so
    far: the Cooking exploration's red apple covers ~45 pixels and at 64x64 its mean colour mixes
    with the table's; one seed at the small preset: Cooked F1 on real Cooking frames 0.15 -> 0.44,
    pretraining F1 0.883 -> 0.890, benchmarks/RESULTS.extra.md)."""

    def validate(self) -> "ModelConfig":
        """UserError for an unknown encoder or sizes the decoders cannot make."""
        if self.encoder not in ENCODERS:
            raise UserError(f"--encoder '{self.encoder}' is not valid; valid: {', '.join(ENCODERS)}")
        check_positive(self, ("width", "embed_dim", "hidden", "max_objects"))
        if self.input_size < 8 or self.input_size & (self.input_size - 1):
            raise UserError(f"--input-size must be a power of two of at least 8 (got {self.input_size})")
        return self


@dataclass(frozen=True)
class PretrainConfig(ConfigMixin):
    """`gentp train pretrain`: f_enc + f_syb + f_seg on a pretraining dataset (Sec. III-B)."""

    epochs: int = 3
    """Passes over the training frames."""
    batch_size: int = 8
    """Frames per optimisation step."""
    lr: float = 2e-3
    """Adam learning rate."""
    weight_decay: float = 0.0
    """Adam weight decay."""
    grad_clip: float = 0.0
    """Clip the gradients' total norm to this before each Adam step (0: off, as in the paper); each
    epoch logs the mean and largest norm before clipping (train/grad_norm, train/grad_norm_max)."""
    seg_weight: float = 1.0
    """Weight of the class-balanced segmentation reconstruction loss."""
    max_frames: int = 0
    """Use only the first N training frames (0: all)."""
    seed: int = 0
    """Seed of initialisation and data order."""
    threads: int = 0
    """CPU threads for torch (0: $GENTP_THREADS if set, else all cores, at most 8)."""
    device: str = "auto"
    """auto (CUDA when present, else CPU), cpu or cuda."""
    record: bool = True
    """Write train.rrd (losses, predicted masks, predicate confusion) into the run folder."""

    def validate(self) -> "PretrainConfig":
        check_positive(self, ("epochs", "batch_size"))
        _check_clip(self.grad_clip)
        _check_device(self.device)
        return self


@dataclass(frozen=True)
class TransitionConfig(ConfigMixin):
    """`gentp train transition`: the skill-effect decoder and transition model (Sec. III-C) or a baseline."""

    epochs: int = 3
    """Passes over the training windows."""
    batch_size: int = 4
    """Trajectory windows per optimisation step."""
    lr: float = 2e-3
    """Adam learning rate."""
    rollout: int = 2
    """Window length: steps predicted autoregressively from the window's first observation in training."""
    effect_dim: int = 32
    """Channels d of the skill-effect map f_aff(skill, x_i) -> (H, W, d)."""
    map_size: int = 32
    """Side of the skill-effect map (pixels of the 128x128 frame map onto it)."""
    layers: int = 2
    """Transformer layers of f_trans (DAF: hidden layers of its dynamics MLP)."""
    heads: int = 2
    """Attention heads of f_trans."""
    reg_weight: float = 1.0
    """Weight of L_reg (L2 to f_enc of the next observation)."""
    syb_weight: float = 1.0
    """Weight of the predicate alignment through f_syb."""
    change_weight: float = 0.0
    """Weight of the extra predicate alignment on the atoms the step changes (0: off, the paper's loss)."""
    false_changes: float = 0.0
    """Weight, beside the changed atoms' 1, of the atoms the model predicts the step changes and it
    did not (with their unchanged label) in the changed-atom term, which otherwise only rewards
    predicting a change (0: off): without it Ours predicted Inside for 46 of 57 places on the
    microwave's roof of its Rearrangement data, with 1 for 4 (benchmarks/roof_place_diag.py;
    thirty-ninth session)."""
    seg_weight: float = 1.0
    """Weight of the mask alignment through f_seg (methods with a segmentation head)."""
    feas_weight: float = 1.0
    """Weight of DAF's feasibility (skill success) loss."""
    param_freqs: int = 0
    """DAF: Fourier frequencies of its 3D-point parameter (0: the point in metres as it is)."""
    grad_clip: float = 0.0
    """Clip the gradients' total norm to this before each Adam step (0: off, as in the paper); each
    epoch logs the mean and largest norm before clipping (train/grad_norm, train/grad_norm_max)."""
    val_fraction: float = 0.25
    """Share of trajectories (the last ones) held out for validation."""
    per_layout: int = 0
    """Use only the first N trajectories of each layout (0: all)."""
    seed: int = 0
    """Seed of initialisation and data order."""
    threads: int = 0
    """CPU threads for torch (0: $GENTP_THREADS if set, else all cores, at most 8)."""
    device: str = "auto"
    """auto (CUDA when present, else CPU), cpu or cuda."""
    record: bool = True
    """Write train.rrd (losses, sample skill-effect maps) into the run folder."""

    def validate(self) -> "TransitionConfig":
        check_positive(self, ("epochs", "batch_size", "rollout", "effect_dim", "map_size", "layers", "heads"))
        if not 0 <= self.param_freqs <= 12:
            raise UserError(f"--param-freqs must lie in 0..12 (got {self.param_freqs})")
        if not 0.0 <= self.val_fraction < 1.0:
            raise UserError(f"--val-fraction must lie in [0, 1) (got {self.val_fraction})")
        _check_clip(self.grad_clip)
        _check_device(self.device)
        return self


def _check_device(device: str) -> None:
    if device not in DEVICES:
        raise UserError(f"--device '{device}' is not valid; valid: {', '.join(DEVICES)}")


def _check_clip(clip: float) -> None:
    if not clip >= 0.0:
        raise UserError(f"--grad-clip must be a norm of at least 0 (0: off; got {clip})")


def check_method(method: str) -> str:
    """``method`` if known; UserError listing the valid methods."""
    if method not in METHODS:
        raise UserError(f"unknown method '{method}'; valid: {', '.join(METHODS)}")
    return method


MODEL_PRESETS: dict[str, ModelConfig] = {
    "debug": ModelConfig(mask_stats=True),
    "small": ModelConfig(input_size=64, width=16, embed_dim=64, hidden=128,    # ~1 s per batch of 16 frames on 2 cores
                         mask_stats=True),
    "paper": ModelConfig(encoder="resnet18", input_size=128, width=64, embed_dim=256, hidden=256),
}

PRETRAIN_PRESETS: dict[str, PretrainConfig] = {
    "debug": PretrainConfig(),
    # 24 epochs (~40 s each on 2 cores): at 8 the validation F1 was still rising (0.77; Cooked 0.75) and
    # the representation read raw food as Cooked in 7.8% of the Cooking exploration frames' food atoms
    # (0.7% at 24; benchmarks/RESULTS.extra.md, forty-first session).
    "small": PretrainConfig(epochs=24, batch_size=16, lr=1e-3),
    "paper": PretrainConfig(epochs=60, batch_size=32, lr=3e-4, weight_decay=1e-5),
}

#: Training fields added since checkpoints were first written, with the value every earlier run had:
#: a checkpoint's config without the field is the same run as one with that value (the chain's
#: finished-step check and ``--resume`` read it so).
ADDED_TRAIN_FIELDS: dict[str, object] = {"false_changes": 0.0, "grad_clip": 0.0}

#: debug and small weigh the predicate alignment 10x and add the changed-atom term: with the paper's
#: weights and 60 exploration trajectories per layout the models learn "nothing changes" (changed
#: atoms predicted: Cooking Ours 0.43 -> 0.88 with them, see benchmarks/RESULTS.md). They also feed
#: DAF's 3D point as Fourier features (``param_freqs``): with the raw point DAF (8 or 40 epochs) barely
#: uses where it places and finds no Rearrangement plan; with them (40 epochs) it plans 6 of 10
#: (benchmarks/RESULTS.md). The paper preset keeps the paper's loss and DAF's raw point.
TRANSITION_PRESETS: dict[str, TransitionConfig] = {
    "debug": TransitionConfig(syb_weight=10.0, change_weight=10.0, param_freqs=4),
    "small": TransitionConfig(epochs=8, batch_size=8, lr=1e-3, rollout=2, effect_dim=64, map_size=32,
                              syb_weight=10.0, change_weight=10.0, param_freqs=4),
    "paper": TransitionConfig(epochs=100, batch_size=16, lr=3e-4, rollout=5, effect_dim=128, map_size=64,
                              layers=4, heads=4),
}


def presets_for(name: str) -> tuple[ModelConfig, PretrainConfig, TransitionConfig]:
    """The three configs of preset ``name``; UserError listing the valid presets."""
    return (preset(MODEL_PRESETS, name, "train"), PRETRAIN_PRESETS[name], TRANSITION_PRESETS[name])
