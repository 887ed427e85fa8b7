"""Inference and online adaptation: teacher probabilities, pseudo-label targets, and
fine-tuning the student on the teaching frames (Adam, bootstrapped cross-entropy)."""

from __future__ import annotations

import copy
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
import torch

from baselines.motadapt.flow import flow_to_color, frame_flows
from baselines.motadapt.losses import balanced_bootstrapped_bce, bootstrapped_bce
from baselines.motadapt.nets import Student, Teacher


def pick_device(name: str = "auto") -> torch.device:
    """``auto``: CUDA when present, else CPU; otherwise the named torch device."""
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(name)


def resize_frame(img: np.ndarray, max_side: int, min_side: int = 0) -> np.ndarray:
    """``img`` shrunk to a long side of at most ``max_side`` px, or enlarged to at least
    ``min_side`` px (0: no limit)."""
    h, w = img.shape[:2]
    if max_side > 0 and max(h, w) > max_side:
        s, interp = max_side / max(h, w), cv2.INTER_AREA
    elif min_side > 0 and max(h, w) < min_side:
        s, interp = min_side / max(h, w), cv2.INTER_LINEAR
    else:
        return img
    size = (max(1, round(w * s)), max(1, round(h * s)))
    return cv2.resize(img, size, interpolation=interp)


def _scaled(img: np.ndarray, scale: float) -> np.ndarray:
    if scale == 1:
        return img
    h, w = img.shape[:2]
    size = (max(1, round(w * scale)), max(1, round(h * scale)))
    return cv2.resize(img, size, interpolation=cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR)


def to_tensor(images: Sequence[np.ndarray], device: torch.device) -> torch.Tensor:
    """uint8 (H, W, 3) images -> float (N, 3, H, W) tensor of 0..255 values."""
    arr = np.stack([np.asarray(i, dtype=np.uint8) for i in images])
    return torch.from_numpy(arr).to(device).permute(0, 3, 1, 2).float()


def _check_frame(frame: np.ndarray) -> None:
    if frame.ndim != 3 or frame.shape[2] != 3 or frame.dtype != np.uint8:
        raise ValueError(f"frames must be uint8 (H, W, 3) RGB, got {frame.dtype} {frame.shape}")


def _to_size(prob: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    if prob.shape == tuple(shape[:2]):
        return prob
    return cv2.resize(prob, (shape[1], shape[0]), interpolation=cv2.INTER_LINEAR)


@torch.no_grad()
def student_prob(student: Student, frame: np.ndarray, device: torch.device,
                 max_side: int = 0, min_side: int = 0) -> np.ndarray:
    """Foreground probability float32 (H, W) of one RGB frame (processed at a long side
    between ``min_side`` and ``max_side``, see ``resize_frame``)."""
    _check_frame(frame)
    small = resize_frame(frame, max_side, min_side)
    logits = student(to_tensor([small], device))[0]
    return _to_size(torch.sigmoid(logits).cpu().numpy().astype(np.float32), frame.shape)


@torch.no_grad()
def teacher_prob(teacher: Teacher, frame: np.ndarray, flow: np.ndarray, device: torch.device,
                 max_side: int = 0, min_side: int = 0) -> np.ndarray:
    """Foreground probability float32 (H, W) of ``frame`` given its motion ``flow`` (H, W, 2)."""
    _check_frame(frame)
    small = resize_frame(frame, max_side, min_side)
    if small.shape[:2] != flow.shape[:2]:
        s = small.shape[1] / flow.shape[1]
        flow = cv2.resize(flow, (small.shape[1], small.shape[0]), interpolation=cv2.INTER_AREA) * s
    logits = teacher(to_tensor([small], device), to_tensor([flow_to_color(flow)], device))[0]
    return _to_size(torch.sigmoid(logits).cpu().numpy().astype(np.float32), frame.shape)


def teacher_probs(teacher: Teacher, frames: Sequence[np.ndarray], device: torch.device,
                  flow_preset: str = "fast", max_side: int = 0,
                  min_side: int = 0) -> list[np.ndarray]:
    """Teacher probabilities of consecutive ``frames`` (flow between neighbours)."""
    small = [resize_frame(f, max_side, min_side) for f in frames]
    flows = frame_flows(small, flow_preset)
    return [teacher_prob(teacher, f, fl, device, max_side, min_side)
            for f, fl in zip(frames, flows, strict=True)]


@dataclass(frozen=True)
class Augment:
    """Random similarity transform per frame and step: scale factor in ``[1/scale, scale]``,
    rotation in ``[-degrees, degrees]``, shift up to ``shift`` of the frame size, mirror
    with probability 0.5; ``copies`` transforms of every frame per step (one batch).
    Pixels moved in from outside the frame are ignored."""

    scale: float = 1.7
    degrees: float = 20.0
    shift: float = 0.15
    copies: int = 1


def _warp(rng: np.random.Generator, aug: Augment, img: np.ndarray, tgt: np.ndarray,
          val: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    h, w = img.shape[:2]
    s = float(np.exp(rng.uniform(-np.log(aug.scale), np.log(aug.scale))))
    angle = float(rng.uniform(-aug.degrees, aug.degrees))
    m = np.asarray(cv2.getRotationMatrix2D((w / 2, h / 2), angle, s), np.float64)
    m[:, 2] += rng.uniform(-aug.shift, aug.shift, 2) * (w, h)
    if rng.random() < 0.5:
        m = np.array([[-1, 0, w - 1], [0, 1, 0]], np.float64) @ np.vstack([m, [0, 0, 1]])
    size, near = (w, h), cv2.INTER_NEAREST
    img = cv2.warpAffine(img, m, size, flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT)
    tgt = cv2.warpAffine(tgt, m, size, flags=near)
    val = cv2.warpAffine(val.astype(np.uint8), m, size, flags=near, borderValue=0) > 0
    return img, tgt, val


def adapt_student(base: Student, frames: Sequence[np.ndarray], targets: Sequence[np.ndarray],
                  valids: Sequence[np.ndarray], *, steps: int, lr: float, seed: int,
                  device: torch.device, max_side: int = 0, min_side: int = 0,
                  augment: Augment | None = None, balanced: bool = False,
                  head_lr_mult: float = 1.0, freeze: int = 0,
                  adapt_scale: float = 1.0) -> tuple[Student, list[float]]:
    """A copy of ``base`` fine-tuned on ``frames`` against soft ``targets`` (float (H, W) in
    [0, 1]) where ``valids`` (bool (H, W)) holds: ``steps`` Adam steps of learning rate
    ``lr`` on all frames at once, batch-norm statistics frozen; with ``augment``, each
    step sees every frame under a fresh random transform (seeded by ``seed``); the stem
    and the first ``freeze`` - 1 residual blocks keep their weights when ``freeze`` > 0
    (see :func:`frozen_prefix`). Frames are taken to their processing size
    (:func:`resize_frame`), then times ``adapt_scale`` (area interpolation below 1; a step
    costs about its square). Returns the adapted network (eval mode) and the loss before
    each step. ValueError as :func:`check_adaptation`."""
    check_adaptation(base, freeze, adapt_scale)
    torch.manual_seed(seed)
    student = copy.deepcopy(base).to(device).eval()
    if steps <= 0 or not frames:
        return student, []
    fixed = frozen_prefix(student, freeze)
    for p in fixed:
        p.requires_grad_(False)
    imgs = [_scaled(resize_frame(f, max_side, min_side), adapt_scale) for f in frames]
    hw = imgs[0].shape[:2]
    if any(i.shape[:2] != hw for i in imgs):
        raise ValueError("teaching frames differ in size")
    size, near = (hw[1], hw[0]), cv2.INTER_NEAREST
    tgt = np.stack([cv2.resize(t.astype(np.float32), size, interpolation=near) for t in targets])
    val = np.stack([cv2.resize(v.astype(np.uint8), size, interpolation=near)
                    for v in valids]).astype(bool)
    x = to_tensor(imgs, device)
    t = torch.from_numpy(tgt).to(device)
    v = torch.from_numpy(val).to(device)
    rng = np.random.default_rng(seed)
    trained = [(n, p) for n, p in student.named_parameters() if p.requires_grad]
    head = [p for n, p in trained if n.startswith("head")]
    rest = [p for n, p in trained if not n.startswith("head")]
    # foreach: one multi-tensor update per step instead of ~10 ops per parameter (the same
    # numbers; torch picks it by itself only on CUDA)
    opt = torch.optim.Adam([{"params": rest, "lr": lr}, {"params": head, "lr": lr * head_lr_mult}],
                           lr=lr, foreach=True)
    loss_fn = balanced_bootstrapped_bce if balanced else bootstrapped_bce
    losses: list[float] = []
    for _ in range(steps):
        if augment is not None:
            warped = [_warp(rng, augment, i, a, b) for _ in range(augment.copies)
                      for i, a, b in zip(imgs, tgt, val, strict=True)]
            x = to_tensor([w[0] for w in warped], device)
            t = torch.from_numpy(np.stack([w[1] for w in warped])).to(device)
            v = torch.from_numpy(np.stack([w[2] for w in warped])).to(device)
        opt.zero_grad(set_to_none=True)
        loss = loss_fn(student(x), t, v)
        losses.append(float(loss.detach()))
        loss.backward()
        opt.step()
    for p in fixed:
        p.requires_grad_(True)
    return student.eval(), losses


def check_adaptation(student: Student, freeze: int, adapt_scale: float) -> None:
    """ValueError, naming the parameter, when ``freeze`` is not a count of ``student``'s
    stages (:func:`frozen_prefix`) or ``adapt_scale`` is not in (0, 4]."""
    if not 0 < adapt_scale <= 4:
        raise ValueError(f"adapt_scale must be in (0, 4], got {adapt_scale}")
    frozen_prefix(student, freeze)


def frozen_prefix(student: Student, freeze: int) -> list[torch.nn.Parameter]:
    """The parameters of the first ``freeze`` stages of ``student``, the stem being the
    first stage and each residual block one more (``freeze`` 0: none). Nothing before
    the first trained stage needs a gradient, so its backward pass is never run: each
    frozen stage saves about two thirds of its share of an adaptation step."""
    stages = [student.stem, *student.body]
    if not 0 <= freeze <= len(stages):
        raise ValueError(f"freeze must be 0..{len(stages)} (the stem and "
                         f"{len(stages) - 1} blocks), got {freeze}")
    return [p for stage in stages[:freeze] for p in stage.parameters()]
