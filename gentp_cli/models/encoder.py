"""f_enc: an object-centric image (C, S, S) -> a D-dim embedding.

Two backbones with one interface, ``forward(images (N, C, S, S)) -> (N, D)``:
:class:`SmallCNN` (strided convs, for the CPU presets) and :class:`ResNet18` (the standard 18-layer
residual network, written here because torchvision may be missing; no pretrained weights).
GroupNorm instead of BatchNorm, so padded slots and frozen reuse need no running statistics.
"""

from __future__ import annotations

import torch
from torch import nn


def _norm(c: int) -> nn.GroupNorm:
    return nn.GroupNorm(min(8, c), c)


class SmallCNN(nn.Module):
    """Four stride-2 conv stages (width, 2w, 4w, 4w) + global average pool + linear to D."""

    def __init__(self, in_ch: int, width: int, dim: int):
        super().__init__()
        chans = [in_ch, width, 2 * width, 4 * width, 4 * width]
        layers: list[nn.Module] = []
        for a, b in zip(chans, chans[1:]):
            layers += [nn.Conv2d(a, b, 3, stride=2, padding=1), _norm(b), nn.ReLU(inplace=True)]
        self.body = nn.Sequential(*layers)
        self.head = nn.Linear(chans[-1] * 4, dim)
        self.pool = nn.AdaptiveAvgPool2d(2)

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        """images (N, C, S, S) -> (N, D)."""
        return self.head(self.pool(self.body(images)).flatten(1))


class _Block(nn.Module):
    def __init__(self, a: int, b: int, stride: int):
        super().__init__()
        self.c1 = nn.Conv2d(a, b, 3, stride, 1, bias=False)
        self.n1 = _norm(b)
        self.c2 = nn.Conv2d(b, b, 3, 1, 1, bias=False)
        self.n2 = _norm(b)
        self.skip = (nn.Sequential(nn.Conv2d(a, b, 1, stride, bias=False), _norm(b))
                     if stride != 1 or a != b else nn.Identity())

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = torch.relu(self.n1(self.c1(x)))
        return torch.relu(self.n2(self.c2(y)) + self.skip(x))


class ResNet18(nn.Module):
    """ResNet-18 (2-2-2-2 basic blocks, widths w, 2w, 4w, 8w; w = 64 is the standard one)."""

    def __init__(self, in_ch: int, width: int, dim: int):
        super().__init__()
        self.stem = nn.Sequential(nn.Conv2d(in_ch, width, 7, 2, 3, bias=False), _norm(width),
                                  nn.ReLU(inplace=True), nn.MaxPool2d(3, 2, 1))
        widths = [width, 2 * width, 4 * width, 8 * width]
        blocks: list[nn.Module] = []
        prev = width
        for i, w in enumerate(widths):
            blocks += [_Block(prev, w, 1 if i == 0 else 2), _Block(w, w, 1)]
            prev = w
        self.blocks = nn.Sequential(*blocks)
        self.head = nn.Linear(prev, dim)

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        """images (N, C, S, S) -> (N, D)."""
        return self.head(self.blocks(self.stem(images)).mean(dim=(2, 3)))


def make_backbone(kind: str, in_ch: int, width: int, dim: int) -> nn.Module:
    """The backbone named ``kind`` (cnn or resnet18)."""
    if kind == "resnet18":
        return ResNet18(in_ch, width, dim)
    if kind == "cnn":
        return SmallCNN(in_ch, width, dim)
    raise ValueError(f"unknown encoder {kind!r}; valid: cnn, resnet18")
