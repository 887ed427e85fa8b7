"""The MotAdapt networks: dilated residual FCNs (teacher: two streams fused by product).

Both networks take a float tensor (N, 3, H, W) of RGB values in 0..255 (the teacher a
second one, the colour-coded flow) and return foreground logits (N, H, W) at the input
size (bilinear upsampling). Presets: ``lite`` (default, fast on a 2-core CPU) and
``paper`` (the paper's block counts: student 16 blocks; teacher 11 + 11 streams, 5 after fusion).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import torch
import torch.nn.functional as F
from torch import nn

_MEAN = (123.7, 116.3, 103.5)
_STD = (58.4, 57.1, 57.4)


@dataclass(frozen=True)
class NetConfig:
    """Network shape: ``stride`` of the stem (2, 4 or 8), ``width`` channels in the residual
    blocks, block counts, and the dilation rates cycled over the blocks."""

    name: str = "lite"
    stride: int = 4
    width: int = 32
    student_blocks: int = 8
    stream_blocks: int = 3
    fused_blocks: int = 3
    dilations: tuple[int, ...] = (1, 2, 4, 8)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["dilations"] = list(self.dilations)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> NetConfig:
        d = dict(d)
        d["dilations"] = tuple(d.get("dilations", (1, 2, 4, 8)))
        return cls(**d)


PRESETS: dict[str, NetConfig] = {
    "lite": NetConfig(),
    "paper": NetConfig(name="paper", stride=8, width=64, student_blocks=16, stream_blocks=11,
                       fused_blocks=5, dilations=(1, 1, 2, 2, 4, 4, 8, 8)),
}


def preset(name: str) -> NetConfig:
    """The named preset (``lite`` or ``paper``); ValueError for any other name."""
    if name not in PRESETS:
        raise ValueError(f"unknown network config {name!r} (use one of {', '.join(PRESETS)})")
    return PRESETS[name]


class ResBlock(nn.Module):
    """conv3x3(dilation) - BN - ReLU - conv3x3(dilation) - BN, plus identity, ReLU."""

    def __init__(self, width: int, dilation: int) -> None:
        super().__init__()
        self.c1 = nn.Conv2d(width, width, 3, padding=dilation, dilation=dilation, bias=False)
        self.b1 = nn.BatchNorm2d(width)
        self.c2 = nn.Conv2d(width, width, 3, padding=dilation, dilation=dilation, bias=False)
        self.b2 = nn.BatchNorm2d(width)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = F.relu(self.b1(self.c1(x)))
        return F.relu(x + self.b2(self.c2(y)))


def _stem(width: int, stride: int) -> nn.Sequential:
    if stride not in (2, 4, 8):
        raise ValueError(f"stem stride must be 2, 4 or 8, got {stride}")
    layers: list[nn.Module] = []
    cin, c = 3, max(8, width // 2)
    s = 1
    while s < stride:
        cout = width if s * 2 == stride else c
        layers += [nn.Conv2d(cin, cout, 3, stride=2, padding=1, bias=False), nn.BatchNorm2d(cout),
                   nn.ReLU(inplace=True)]
        cin, s = cout, s * 2
    return nn.Sequential(*layers)


def _blocks(cfg: NetConfig, n: int, offset: int = 0) -> nn.Sequential:
    d = cfg.dilations
    return nn.Sequential(*(ResBlock(cfg.width, d[(offset + i) % len(d)]) for i in range(n)))


def _normalise(x: torch.Tensor) -> torch.Tensor:
    mean = torch.tensor(_MEAN, dtype=x.dtype, device=x.device).view(1, 3, 1, 1)
    std = torch.tensor(_STD, dtype=x.dtype, device=x.device).view(1, 3, 1, 1)
    return (x - mean) / std


class Student(nn.Module):
    """Appearance-only FCN: stem, ``student_blocks`` dilated residual blocks, 1x1 head."""

    def __init__(self, cfg: NetConfig) -> None:
        super().__init__()
        self.cfg = cfg
        self.stem = _stem(cfg.width, cfg.stride)
        self.body = _blocks(cfg, cfg.student_blocks)
        self.head = nn.Conv2d(cfg.width, 1, 1)

    def forward(self, rgb: torch.Tensor) -> torch.Tensor:
        y = self.head(self.body(self.stem(_normalise(rgb))))
        return F.interpolate(y, size=rgb.shape[-2:], mode="bilinear", align_corners=False)[:, 0]


class Teacher(nn.Module):
    """Two-stream FCN: appearance (RGB) and motion (flow colours) streams of
    ``stream_blocks`` blocks, fused by multiplying their ReLU'd activations, then
    ``fused_blocks`` dilated blocks and a 1x1 head."""

    def __init__(self, cfg: NetConfig) -> None:
        super().__init__()
        self.cfg = cfg
        self.app_stem = _stem(cfg.width, cfg.stride)
        self.app = _blocks(cfg, cfg.stream_blocks)
        self.mot_stem = _stem(cfg.width, cfg.stride)
        self.mot = _blocks(cfg, cfg.stream_blocks)
        self.fused = _blocks(cfg, cfg.fused_blocks, offset=cfg.stream_blocks)
        self.head = nn.Conv2d(cfg.width, 1, 1)

    def fuse(self, rgb: torch.Tensor, flow_rgb: torch.Tensor) -> torch.Tensor:
        """The fused feature map: ReLU(appearance) * ReLU(motion)."""
        a = F.relu(self.app(self.app_stem(_normalise(rgb))))
        m = F.relu(self.mot(self.mot_stem(_normalise(flow_rgb))))
        return a * m

    def forward(self, rgb: torch.Tensor, flow_rgb: torch.Tensor) -> torch.Tensor:
        y = self.head(self.fused(self.fuse(rgb, flow_rgb)))
        return F.interpolate(y, size=rgb.shape[-2:], mode="bilinear", align_corners=False)[:, 0]


def build(kind: str, cfg: NetConfig) -> Student | Teacher:
    """A fresh ``student`` or ``teacher`` network of shape ``cfg``."""
    if kind == "student":
        return Student(cfg)
    if kind == "teacher":
        return Teacher(cfg)
    raise ValueError(f"unknown network kind {kind!r} (student or teacher)")
