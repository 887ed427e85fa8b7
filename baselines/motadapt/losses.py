"""Bootstrapped cross-entropy (Wu et al. 2016): per image, the mean of the hardest
``fraction`` (25%) of the valid pixel losses; ignored pixels contribute nothing."""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F

IGNORE = 255


def bootstrapped_bce(logits: torch.Tensor, target: torch.Tensor, valid: torch.Tensor | None = None,
                     fraction: float = 0.25) -> torch.Tensor:
    """Bootstrapped binary cross-entropy of foreground ``logits`` (N, H, W) against soft
    ``target`` probabilities (N, H, W) in [0, 1] where ``valid`` (bool, N, H, W) is True.

    Per image: the mean of the ``ceil(fraction * n_valid)`` largest pixel losses (natural
    log units); the result is the mean over images that have a valid pixel, and 0 (still
    attached to the graph) when none has.
    """
    if not 0 < fraction <= 1:
        raise ValueError(f"fraction must be in (0, 1], got {fraction}")
    losses = F.binary_cross_entropy_with_logits(logits, target.to(logits.dtype), reduction="none")
    if valid is None:
        valid = torch.ones_like(losses, dtype=torch.bool)
    per_image: list[torch.Tensor] = []
    for loss_i, valid_i in zip(losses.flatten(1), valid.flatten(1), strict=True):
        vals = loss_i[valid_i]
        if vals.numel() == 0:
            continue
        k = max(1, math.ceil(fraction * vals.numel()))
        per_image.append(torch.topk(vals, k, sorted=False).values.mean())
    if not per_image:
        return logits.sum() * 0.0
    return torch.stack(per_image).mean()


def balanced_bootstrapped_bce(logits: torch.Tensor, target: torch.Tensor,
                              valid: torch.Tensor | None = None,
                              fraction: float = 0.25) -> torch.Tensor:
    """Class-balanced bootstrapped binary cross-entropy: per image, the bootstrapped loss
    (mean of the hardest ``fraction``) of the foreground pixels (target > 0.5) and of the
    background pixels, averaged with equal weight. The teacher's confident positives are
    a few hundred pixels against tens of thousands of negatives; unbalanced, the hardest
    25% are nearly all negatives and a few steps drive the student to "no object"."""
    if not 0 < fraction <= 1:
        raise ValueError(f"fraction must be in (0, 1], got {fraction}")
    target = target.to(logits.dtype)
    losses = F.binary_cross_entropy_with_logits(logits, target, reduction="none")
    if valid is None:
        valid = torch.ones_like(losses, dtype=torch.bool)
    fg = target > 0.5
    per_image: list[torch.Tensor] = []
    for loss_i, valid_i, fg_i in zip(losses.flatten(1), valid.flatten(1), fg.flatten(1),
                                     strict=True):
        parts = []
        for sel in (valid_i & fg_i, valid_i & ~fg_i):
            vals = loss_i[sel]
            if vals.numel() == 0:
                continue
            k = max(1, math.ceil(fraction * vals.numel()))
            parts.append(torch.topk(vals, k, sorted=False).values.mean())
        if parts:
            per_image.append(torch.stack(parts).mean())
    if not per_image:
        return logits.sum() * 0.0
    return torch.stack(per_image).mean()


def bootstrapped_ce(logits: torch.Tensor, labels: torch.Tensor,
                    fraction: float = 0.25) -> torch.Tensor:
    """Bootstrapped cross-entropy against hard ``labels`` (N, H, W): 0 background,
    1 foreground, 255 ignored."""
    valid = labels != IGNORE
    target = (labels == 1).to(logits.dtype)
    return bootstrapped_bce(logits, target, valid, fraction)
