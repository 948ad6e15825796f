"""The pretrained representation (Sec. III-B): f_enc, f_syb and (optionally) f_seg together.

``encode(batch) -> x (B, K, D)``; ``decode_symbols(x) -> (B, K, U), (B, K, K, Bn)`` logits;
``decode_mask(x) -> (B, K, S, S)`` logits at the model's input side S. Padded slots
(``valid`` False) get a zero embedding and are never run through the encoder.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import torch
from torch import nn

from ..symbols import BINARY, UNARY
from ..train.config import ModelConfig
from .encoder import make_backbone
from .heads import MaskDecoder, SymbolHeads
from .observation import mask_colour, object_inputs


class Representation(nn.Module):
    """f_enc + f_syb + f_seg (f_seg is absent when ``cfg.seg`` is False)."""

    def __init__(self, cfg: ModelConfig, unary: tuple[str, ...] = UNARY, binary: tuple[str, ...] = BINARY):
        super().__init__()
        self.cfg = cfg
        self.unary_names, self.binary_names = tuple(unary), tuple(binary)
        in_ch = 8 if cfg.use_depth else 6
        self.encoder = make_backbone(cfg.encoder, in_ch, cfg.width, cfg.embed_dim)
        self.symbols = SymbolHeads(cfg.embed_dim, cfg.hidden, len(unary), len(binary))
        self.seg = MaskDecoder(cfg.embed_dim, cfg.width, cfg.input_size) if cfg.seg else None
        self.stats = nn.Linear(4, cfg.embed_dim) if cfg.mask_stats else None

    @property
    def dim(self) -> int:
        return self.cfg.embed_dim

    @property
    def mask_size(self) -> int:
        return self.cfg.input_size

    def encode(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        """batch (see :mod:`.observation`: rgb (B,3,S,S), masks (B,K,S,S), valid (B,K)) -> x (B, K, D);
        with ``cfg.mask_stats`` plus a linear map of :func:`~.observation.mask_colour` (of the batch's
        full-resolution ``colour`` (B, K, 4) with ``cfg.full_res_colour``)."""
        images = object_inputs(batch, self.cfg.input_size, self.cfg.use_depth)   # (B, K, C, s, s)
        valid = batch["valid"]
        B, K = valid.shape
        out = images.new_zeros(B, K, self.cfg.embed_dim)
        if valid.any():
            out[valid] = self.encoder(images[valid])
            if self.stats is not None:
                stats = batch["colour"] if self.cfg.full_res_colour else mask_colour(batch, self.cfg.input_size)
                out[valid] = out[valid] + self.stats(stats[valid])
        return out

    def decode_symbols(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """x (B, K, D) -> unary logits (B, K, U), binary logits (B, K, K, Bn)."""
        return self.symbols(x)

    def decode_mask(self, x: torch.Tensor, valid: torch.Tensor | None = None) -> torch.Tensor:
        """x (B, K, D) -> mask logits (B, K, S, S); RuntimeError for a symbol-only representation.
        With ``valid`` (B, K) only those slots go through f_seg and the others get logits 0: the
        losses and meters weigh a padded slot 0, and a frame has about half its K slots (an Ours
        training step 1.7x faster, as the deconvolutions dominate it; ``benchmarks/train_step_bench.py``)."""
        if self.seg is None:
            raise RuntimeError("this representation was trained without f_seg (--no-seg)")
        if valid is None:
            return self.seg(x)
        S = self.cfg.input_size
        out = x.new_zeros(*valid.shape, S, S)
        if valid.any():
            out[valid] = self.seg(x[valid].unsqueeze(0))[0]
        return out

    @contextmanager
    def decoders_frozen(self) -> Iterator[None]:
        """Inside, f_syb and f_seg take no gradient, while what they decode still passes one back to
        the embeddings: the alignment of predicted states trains the transition (and a trained-along
        encoder), never the decoders (Sec. III-C, "we freeze the decoder networks f_syb and f_seg").
        A no-op for a frozen representation; for one trained from scratch (w.o. pre) the decoders learn
        only from the observed frames, else they learn to read the predicted states and unlearn the
        encoder's (Ours w.o. pre read InHand with F1 0.00 on its own training frames)."""
        params = [p for m in (self.symbols, self.seg) if m is not None for p in m.parameters() if p.requires_grad]
        for p in params:
            p.requires_grad_(False)
        try:
            yield
        finally:
            for p in params:
                p.requires_grad_(True)

    def forward(self, batch: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """All outputs: x (B,K,D), unary (B,K,U), binary (B,K,K,Bn) and, with f_seg, mask (B,K,S,S)."""
        x = self.encode(batch)
        unary, binary = self.decode_symbols(x)
        out = {"x": x, "unary": unary, "binary": binary}
        if self.seg is not None:
            out["mask"] = self.decode_mask(x)
        return out
