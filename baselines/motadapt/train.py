"""Training the unadapted networks on a DAVIS-style index (real DAVIS or the synthetic
world's DAVIS layout): every annotated frame is a sample, foreground = any object id,
255 = void (ignored). The teacher also gets the flow to the next frame (the previous
one's, reversed, for a sequence's last frame).

Deterministic for a seed and thread count: the network is initialised from ``seed``,
batch ``s`` is drawn from ``numpy.random.default_rng([seed, s])``, so a resumed run
gives the same bytes as an uninterrupted one. Checkpoints (``<out>.ckpt``) and the final
weights are written atomically.
"""

from __future__ import annotations

import io
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import cv2
import numpy as np
import torch

from baselines.motadapt.flow import dis_flow, flow_to_color
from baselines.motadapt.losses import IGNORE, bootstrapped_ce
from baselines.motadapt.nets import build, preset
from baselines.motadapt.variety import vary
from baselines.motadapt.weights import save_weights
from ivos_bench.atomic import write_bytes
from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.progress import progress_bar

KINDS = ("student", "teacher")
AUGMENTS = ("basic", "variety")


class IndexLike(Protocol):
    """The part of ``ivos_bench.open_index``'s Index that training reads."""

    def sequences(self, **sel: Any) -> Any: ...
    def frames(self, **sel: Any) -> Any: ...
    def image(self, seq: str, frame: int) -> np.ndarray: ...
    def mask(self, seq: str, frame: int) -> np.ndarray: ...


@dataclass
class Sample:
    """One training sample at training size: RGB, labels (0/1/255) and, for the teacher,
    the frame's motion (float32 (H, W, 2), pixels at this size)."""

    image: np.ndarray
    labels: np.ndarray
    flow: np.ndarray | None = None


@dataclass(frozen=True)
class TrainSettings:
    """Optimisation settings: steps, seed, batch size, Adam ``lr``, training long side
    ``max_side`` (px), crop size (px, square cap), checkpoint period (steps), threads;
    ``augment``: ``basic`` (crop, mirror, brightness) or ``variety`` (those, then
    :mod:`baselines.motadapt.variety`); ``device``: ``auto`` (CUDA when present, else the
    CPU), ``cpu``, ``cuda``, ``cuda:1``, ..."""

    steps: int = 2000
    seed: int = 0
    batch: int = 4
    lr: float = 1e-3
    max_side: int = 320
    crop: int = 160
    checkpoint_every: int = 100
    threads: int = 1
    flow_preset: str = "fast"
    augment: str = "basic"
    device: str = "auto"


def _fit(img: np.ndarray, max_side: int, interp: int) -> np.ndarray:
    h, w = img.shape[:2]
    if max_side <= 0 or max(h, w) <= max_side:
        return img
    s = max_side / max(h, w)
    return cv2.resize(img, (max(1, round(w * s)), max(1, round(h * s))), interpolation=interp)


def labels_from_mask(mask: np.ndarray) -> np.ndarray:
    """Index label map (0 bg, ids, 255 void) -> uint8 0 background / 1 object / 255 ignored."""
    out = (mask > 0).astype(np.uint8)
    out[mask == IGNORE] = IGNORE
    return out


def load_samples(idx: IndexLike, kind: str, settings: TrainSettings,
                 split: str | None = "train") -> list[Sample]:
    """Every annotated frame of ``split`` (all sequences when no sequence has that split)."""
    seqs = idx.sequences()
    if split is not None and "split" in seqs and (seqs["split"] == split).any():
        seqs = seqs[seqs["split"] == split]
    samples: list[Sample] = []
    for seq in sorted(seqs["sequence_id"]):
        frames = idx.frames(sequence=seq).sort_values("frame_index")
        order = [int(i) for i in frames["frame_index"]]
        annotated = [int(i) for i in frames.loc[frames["annotated"].astype(bool), "frame_index"]]
        for fi in annotated:
            img = _fit(idx.image(seq, fi), settings.max_side, cv2.INTER_AREA)
            lab = labels_from_mask(idx.mask(seq, fi))
            lab = cv2.resize(lab, (img.shape[1], img.shape[0]), interpolation=cv2.INTER_NEAREST)
            flow = None
            if kind == "teacher":
                pos = order.index(fi)
                if len(order) < 2:
                    flow = np.zeros((*img.shape[:2], 2), np.float32)
                elif pos + 1 < len(order):
                    nxt = _fit(idx.image(seq, order[pos + 1]), settings.max_side, cv2.INTER_AREA)
                    flow = dis_flow(img, nxt, settings.flow_preset)
                else:
                    prv = _fit(idx.image(seq, order[pos - 1]), settings.max_side, cv2.INTER_AREA)
                    flow = -dis_flow(img, prv, settings.flow_preset)
            samples.append(Sample(img, lab, flow))
    if not samples:
        raise IvosError("the index has no annotated frames to train on")
    return samples


def _batch(samples: list[Sample], rng: np.random.Generator, settings: TrainSettings
           ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
    picks = rng.integers(0, len(samples), settings.batch)
    chosen = [samples[int(i)] for i in picks]
    h = min(min(s.image.shape[0] for s in chosen), settings.crop)
    w = min(min(s.image.shape[1] for s in chosen), settings.crop)
    imgs, flows, labs = [], [], []
    # variety draws from a child stream: the basic draws (picks, crops, flips, gains) and so
    # the "basic" batches stay what they were
    vrng = rng.spawn(1)[0] if settings.augment == "variety" else None
    for s in chosen:
        y = int(rng.integers(0, s.image.shape[0] - h + 1))
        x = int(rng.integers(0, s.image.shape[1] - w + 1))
        flip = bool(rng.integers(0, 2))
        gain = float(rng.uniform(0.8, 1.2))
        img = s.image[y:y + h, x:x + w].astype(np.float32) * gain
        lab = s.labels[y:y + h, x:x + w]
        fl = None if s.flow is None else s.flow[y:y + h, x:x + w].copy()
        if flip:
            img, lab = img[:, ::-1], lab[:, ::-1]
            if fl is not None:
                fl = fl[:, ::-1].copy()
                fl[..., 0] *= -1
        img = np.clip(img, 0, 255)
        if vrng is not None:
            img = vary(np.ascontiguousarray(img), np.ascontiguousarray(lab), vrng,
                       background=fl is None)
        imgs.append(img)
        labs.append(lab)
        if fl is not None:
            flows.append(flow_to_color(fl).astype(np.float32))
    return (np.stack(imgs), np.stack(flows) if flows else None, np.stack(labs))


def _ckpt_path(out: Path) -> Path:
    return out.with_name(out.name + ".ckpt")


def train(kind: str, idx: IndexLike, out: str | Path, *, config: str = "lite",
          settings: TrainSettings | None = None, resume: bool = False,
          fingerprint: str | None = None, progress: bool | None = None,
          on_step: Callable[[int, float], None] | None = None) -> list[float]:
    """Train a fresh ``kind`` (student|teacher) network of preset ``config`` on ``idx`` and
    write its weights to ``out``; checkpoints to ``<out>.ckpt`` every
    ``checkpoint_every`` steps; ``resume`` continues from that checkpoint. Returns the
    loss of each step run here."""
    if kind not in KINDS:
        raise IvosError(f"unknown network {kind!r} (use student or teacher)")
    s = settings or TrainSettings()
    if s.augment not in AUGMENTS:
        raise IvosError(f"unknown augmentation {s.augment!r} (use {' or '.join(AUGMENTS)})")
    cfg = preset(config)
    out = Path(out)
    if s.threads > 0:
        torch.set_num_threads(s.threads)
    dev = _device(s.device)
    if dev.type == "cuda":  # cuBLAS is deterministic only with a fixed workspace
        os.environ.setdefault("CUBLAS_WORKSPACE_CONFIG", ":4096:8")
    torch.use_deterministic_algorithms(True)
    torch.manual_seed(s.seed)
    net = build(kind, cfg).to(dev)
    opt = torch.optim.Adam(net.parameters(), lr=s.lr)
    start = 0
    ckpt = _ckpt_path(out)
    if resume and ckpt.is_file():
        start = _load_checkpoint(ckpt, net, opt, kind, config, s)
    samples = load_samples(idx, kind, s)
    net.train()
    losses: list[float] = []
    bar = progress_bar(total=s.steps, initial=start, desc=f"train {kind}", unit="step",
                       show=progress)
    for step in range(start, s.steps):
        rng = np.random.default_rng([s.seed, step])
        imgs, flows, labs = _batch(samples, rng, s)
        x = torch.from_numpy(imgs).permute(0, 3, 1, 2).contiguous().to(dev)
        y = torch.from_numpy(np.ascontiguousarray(labs)).to(dev)
        if flows is not None:
            f = torch.from_numpy(flows).permute(0, 3, 1, 2).contiguous().to(dev)
            logits = net(x, f)
        else:
            logits = net(x)
        loss = bootstrapped_ce(logits, y)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        losses.append(float(loss.detach()))
        bar.update(1)
        bar.set_postfix(loss=f"{losses[-1]:.3f}")
        if on_step is not None:
            on_step(step, losses[-1])
        done = step + 1
        if done % s.checkpoint_every == 0 or done == s.steps:
            _save_checkpoint(ckpt, net, opt, kind, config, s, done)
    bar.close()
    meta = {"steps": s.steps, "seed": s.seed, "batch": s.batch, "lr": s.lr,
            "max_side": s.max_side, "crop": s.crop, "threads": s.threads,
            **({"augment": s.augment} if s.augment != "basic" else {}),
            **({"device": dev.type} if dev.type != "cpu" else {}),
            "samples": len(samples), "data_fingerprint": fingerprint or "",
            "final_loss": losses[-1] if losses else None}
    save_weights(out, net.eval(), kind, cfg, meta)
    return losses


def _device(name: str) -> torch.device:
    """The torch device ``name`` names (``auto``: CUDA when present); IvosError when torch
    does not know it or it is not available here."""
    from baselines.motadapt.adapt import pick_device

    try:
        dev = pick_device(name)
    except RuntimeError as exc:
        raise IvosError(f"unknown device {name!r} (use auto, cpu, cuda or cuda:N)") from exc
    if dev.type == "cuda" and not torch.cuda.is_available():
        raise IvosError(f"device {name!r}: CUDA is not available on this machine")
    return dev


def _save_checkpoint(path: Path, net: torch.nn.Module, opt: torch.optim.Optimizer, kind: str,
                     config: str, s: TrainSettings, step: int) -> None:
    buf = io.BytesIO()
    torch.save({"kind": kind, "config": config, "seed": s.seed, "step": step,
                "augment": s.augment, "model": net.state_dict(),
                "optimizer": opt.state_dict()}, buf)
    write_bytes(path, buf.getvalue())


def _load_checkpoint(path: Path, net: torch.nn.Module, opt: torch.optim.Optimizer, kind: str,
                     config: str, s: TrainSettings) -> int:
    try:
        data = torch.load(path, map_location="cpu", weights_only=True)
        meta = (data["kind"], data["config"], data["seed"])
        augment = str(data.get("augment", "basic"))
    except Exception as exc:
        raise InputUnreadable(f"not a readable checkpoint ({type(exc).__name__})",
                              file=path) from exc
    if meta != (kind, config, s.seed):
        raise IvosError(f"checkpoint is for {meta[0]} / {meta[1]} / seed {meta[2]}, not "
                        f"{kind} / {config} / seed {s.seed}", file=path)
    if augment != s.augment:
        raise IvosError(f"checkpoint was trained with --augment {augment}, not {s.augment}",
                        file=path)
    net.load_state_dict(data["model"])
    opt.load_state_dict(data["optimizer"])
    return int(data["step"])
