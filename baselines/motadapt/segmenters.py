"""The registered MotAdapt segmenters: ``baseline``, ``teacher``, ``motadapt-continuous``
(MotAdapt-1) and ``motadapt-discrete`` (MotAdapt-2). docs/motadapt.md has the details."""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal

import numpy as np

from ivos_bench.errors import IvosError
from ivos_bench.segmenter import Segmenter, TeachInfo

#: Adaptation learning rate per network preset when ``lr`` is 0 (docs/motadapt.md: the
#: paper's 1e-5 barely moves the small lite network in 15 steps).
PRESET_LR = {"lite": 1e-3, "paper": 1e-5}
#: Adaptation steps per preset when ``steps`` is 0 (the paper: 15).
PRESET_STEPS = {"lite": 50, "paper": 15}
#: The head's learning rate as a multiple of ``lr`` per preset when ``head_lr_mult`` is 0.
PRESET_HEAD_LR_MULT = {"lite": 20.0, "paper": 1.0}
#: The adaptation loss per preset when ``loss`` is ``auto``.
PRESET_LOSS = {"lite": "balanced", "paper": "bootstrapped"}


@dataclass
class BaselineConfig:
    """``weights``: student weights file ('' = bundled ``config`` weights); ``config``:
    lite|paper; ``device``: auto|cpu|cuda; ``threads``: torch CPU threads (0 = leave as is);
    ``max_side``: process frames at most this many pixels on their long side (0 = native);
    ``min_side``: enlarge shorter frames to this long side (-1 = the long side the weights
    were trained at, 0 = never)."""

    weights: str = field(default="", metadata={"help": "weights file ('' = bundled)"})
    config: Literal["lite", "paper"] = field(default="lite", metadata={"help": "network preset"})
    device: str = field(default="auto", metadata={"help": "auto (CUDA when present), cpu, cuda"})
    threads: int = field(default=0, metadata={"help": "torch CPU threads (0 = torch's default)"})
    max_side: int = field(default=0, metadata={"help": "long side limit, px (0 = native)"})
    min_side: int = field(default=-1, metadata={"help": "enlarge frames to this long side, px "
                                                        "(-1 = the weights' training side, "
                                                        "0 = never)"})


@dataclass
class TeacherConfig(BaselineConfig):
    """As :class:`BaselineConfig` (``weights`` = teacher weights), plus ``flow_preset``:
    OpenCV DIS preset ultrafast|fast|medium."""

    flow_preset: Literal["ultrafast", "fast", "medium"] = field(
        default="fast", metadata={"help": "OpenCV DIS optical-flow preset"})


@dataclass
class MotAdaptConfig(BaselineConfig):
    """As :class:`BaselineConfig` (``weights`` = student weights), plus the teacher's
    weights, the adaptation (``steps``, ``lr``: 0 = the preset's; ``adapt_scale``: the
    teaching frames' relative size; ``freeze``: leading stages kept fixed), the discrete
    pseudo-label settings (0 = the dataset's: IVOS 3 / 20 px, DAVIS 15 / 220 px) and the
    human segmenter (``module:callable`` or ``none``)."""

    teacher_weights: str = field(default="", metadata={"help": "teacher weights ('' = bundled)"})
    steps: int = field(default=0, metadata={"help": "adaptation steps (0 = preset's: lite 50, "
                                                    "paper 15)"})
    lr: float = field(default=0.0, metadata={"help": "adaptation lr (0 = preset's: lite 1e-3, "
                                                     "paper 1e-5)"})
    head_lr_mult: float = field(default=0.0, metadata={"help": "head lr / lr (0 = preset's: "
                                                               "lite 20, paper 1)"})
    adapt_scale: float = field(default=1.0, metadata={"help": "teaching frames' size while "
                                                              "adapting, relative to "
                                                              "segmenting (live: 0.75)"})
    freeze: int = field(default=0, metadata={"help": "leading stages (the stem, then blocks) "
                                                     "kept fixed while adapting"})
    loss: Literal["auto", "bootstrapped", "balanced"] = field(
        default="auto", metadata={"help": "adaptation loss (auto = preset's: lite balanced, "
                                          "paper bootstrapped)"})
    augment: bool = field(default=True, metadata={"help": "random similarity transforms while "
                                                          "adapting"})
    aug_copies: int = field(default=1, metadata={"help": "augmented copies of each teaching "
                                                         "frame per step"})
    pos_threshold: float = field(default=0.8, metadata={"help": "positive threshold"})
    erosion: int = field(default=0, metadata={"help": "positive erosion, px (0 = dataset's)"})
    neg_distance: float = field(default=0.0, metadata={"help": "negative distance, px "
                                                               "(0 = dataset's)"})
    human_segmenter: str = field(default="baselines.motadapt.human:skin_mask",
                                 metadata={"help": "module:callable or none"})
    human_label: Literal["ignore", "negative"] = field(
        default="ignore", metadata={"help": "discrete label of the human's pixels within "
                                            "neg_distance of the object: ignore (as the "
                                            "public code) or negative"})
    flow_preset: Literal["ultrafast", "fast", "medium"] = field(
        default="fast", metadata={"help": "OpenCV DIS optical-flow preset"})


class _TorchSegmenter(Segmenter):
    protocols: ClassVar[tuple[str, ...]] = ("hri", "unsupervised")

    def __init__(self, config: Any = None) -> None:
        super().__init__(config)
        import torch

        from baselines.motadapt.adapt import pick_device

        if self.config.threads > 0:
            torch.set_num_threads(self.config.threads)
        try:
            self._device = pick_device(self.config.device)
        except RuntimeError as exc:
            raise IvosError(f"device {self.config.device!r}: {exc}") from exc

    def _load(self, kind: str, weights: str) -> Any:
        from baselines.motadapt.weights import resolve

        try:
            net = resolve(kind, weights, self.config.config).to(self._device)
        except ValueError as exc:
            raise IvosError(str(exc)) from exc
        if kind == "student" or not hasattr(self, "_min_side"):
            ms = self.config.min_side
            if ms < 0:  # the training long side: smaller frames show objects too small
                ms = int(getattr(net, "meta", {}).get("max_side") or 0)
            self._min_side = ms
        return net


class Baseline(_TorchSegmenter):
    """The student network without adaptation (the paper's baseline)."""

    name = "baseline"
    description = "MotAdapt student (appearance FCN) without adaptation"
    Config = BaselineConfig

    def __init__(self, config: BaselineConfig | None = None) -> None:
        super().__init__(config)
        self._student = self._load("student", self.config.weights)

    def segment(self, frame: np.ndarray) -> np.ndarray:
        from baselines.motadapt.adapt import student_prob

        return student_prob(self._student, frame, self._device, self.config.max_side,
                            self._min_side)


class TeacherSegmenter(_TorchSegmenter):
    """The motion + appearance teacher alone: needs consecutive frames (flow)."""

    name = "teacher"
    description = "MotAdapt teacher (appearance x motion FCN on DIS flow), no adaptation"
    Config = TeacherConfig

    def __init__(self, config: TeacherConfig | None = None) -> None:
        super().__init__(config)
        self._teacher = self._load("teacher", self.config.weights)
        self._prev: np.ndarray | None = None

    def teach(self, frames: Sequence[np.ndarray], masks: Sequence[np.ndarray] | None = None,
              info: TeachInfo | None = None) -> None:
        self._prev = None  # nothing to learn; start a new video

    def begin_sequence(self, sequence_id: str, frame_indices: Sequence[int]) -> None:
        self._prev = None

    def segment(self, frame: np.ndarray) -> np.ndarray:
        """Uses the previous frame given to ``segment`` for motion (none: zero flow)."""
        from baselines.motadapt.adapt import teacher_prob
        from baselines.motadapt.flow import dis_flow

        prev, self._prev = self._prev, frame
        if prev is None or prev.shape != frame.shape:
            flow = np.zeros((*frame.shape[:2], 2), np.float32)
        else:
            flow = -dis_flow(frame, prev, self.config.flow_preset)
        return teacher_prob(self._teacher, frame, flow, self._device, self.config.max_side,
                           self._min_side)

    def segment_video(self, frames: Iterable[np.ndarray]) -> Iterator[np.ndarray]:
        """Each frame with the forward flow to the next (the last: the reversed flow back)."""
        from baselines.motadapt.adapt import resize_frame, teacher_prob
        from baselines.motadapt.flow import dis_flow

        ms, mn, preset = self.config.max_side, self._min_side, self.config.flow_preset
        prev: np.ndarray | None = None
        cur: np.ndarray | None = None
        for nxt in frames:
            if cur is not None:
                flow = dis_flow(resize_frame(cur, ms, mn), resize_frame(nxt, ms, mn), preset)
                yield teacher_prob(self._teacher, cur, flow, self._device, ms, mn)
            prev, cur = cur, nxt
        if cur is not None:
            if prev is None:
                small = resize_frame(cur, ms, mn)
                flow = np.zeros((*small.shape[:2], 2), np.float32)
            else:
                flow = -dis_flow(resize_frame(cur, ms, mn), resize_frame(prev, ms, mn), preset)
            yield teacher_prob(self._teacher, cur, flow, self._device, ms, mn)


def _warm_optimiser() -> None:
    """Import now what torch's first optimiser imports (torch._dynamo: about 1 s on
    a 2-core CPU), so that it is paid when the segmenter loads, not inside the first
    ``teach``, where a live session would wait for it."""
    import torch

    torch.optim.Adam([torch.zeros(1, requires_grad=True)])


class _MotAdapt(_TorchSegmenter):
    Config = MotAdaptConfig
    discrete: ClassVar[bool] = True
    #: live: adapt on the teaching frames at 0.75 of their size, about half the time
    #: (docs/motadapt.md, "Adaptation speed": what it costs in accuracy)
    live_params: ClassVar[Mapping[str, str]] = {"adapt_scale": "0.75"}

    def __init__(self, config: MotAdaptConfig | None = None) -> None:
        super().__init__(config)
        from baselines.motadapt.human import load_human_segmenter

        self._human = load_human_segmenter(self.config.human_segmenter)
        self._base = self._load("student", self.config.weights)
        self._teacher = self._load("teacher", self.config.teacher_weights)
        self._student = self._base
        self._labels: list[np.ndarray] = []
        self.losses: list[float] = []
        from baselines.motadapt.adapt import check_adaptation

        try:
            check_adaptation(self._base, self.config.freeze, self.config.adapt_scale)
        except ValueError as exc:
            raise IvosError(f"--param {exc}") from exc
        _warm_optimiser()

    def _lr(self) -> float:
        if self.config.lr > 0:
            return float(self.config.lr)
        return PRESET_LR.get(self.config.config, 1e-5)

    def _steps(self) -> int:
        if self.config.steps > 0:
            return int(self.config.steps)
        return PRESET_STEPS.get(self.config.config, 15)

    def _head_lr_mult(self) -> float:
        if self.config.head_lr_mult > 0:
            return float(self.config.head_lr_mult)
        return PRESET_HEAD_LR_MULT.get(self.config.config, 1.0)

    def _balanced(self) -> bool:
        loss = self.config.loss
        if loss == "auto":
            loss = PRESET_LOSS.get(self.config.config, "bootstrapped")
        return loss == "balanced"

    def teach(self, frames: Sequence[np.ndarray], masks: Sequence[np.ndarray] | None = None,
              info: TeachInfo | None = None) -> None:
        """Pseudo-label ``frames`` (consecutive, >= 2 for motion) with the teacher, humans
        removed, and adapt a fresh copy of the student on them."""
        from baselines.motadapt.adapt import Augment, adapt_student, teacher_probs
        from baselines.motadapt.pseudo import (
            PseudoParams,
            continuous_target,
            discrete_labels,
            params_for,
            remove_human,
            soft_to_labels,
        )

        frames = list(frames)
        if not frames:
            raise IvosError("teach() needs at least one frame")
        info = info or TeachInfo(protocol="hri", sequence_id="")
        ds = params_for(info.dataset, max(frames[0].shape[:2]))
        params = PseudoParams(self.config.pos_threshold, self.config.erosion or ds.erosion,
                              self.config.neg_distance or ds.neg_distance)
        probs = teacher_probs(self._teacher, frames, self._device, self.config.flow_preset,
                              self.config.max_side, self._min_side)
        targets, valids, self._labels = [], [], []
        for frame, prob in zip(frames, probs, strict=True):
            human = np.asarray(self._human(frame), bool)
            p = remove_human(prob, human)
            if self.discrete:
                known = human if self.config.human_label == "negative" else None
                labels = discrete_labels(p, params, negative=known)
                targets.append((labels == 1).astype(np.float32))
                valids.append(labels != 255)
            else:
                soft = continuous_target(p)
                labels = soft_to_labels(soft)
                targets.append(soft)
                valids.append(np.ones(soft.shape, bool))
            self._labels.append(labels)
        self._student, self.losses = adapt_student(
            self._base, frames, targets, valids, steps=self._steps(), lr=self._lr(),
            seed=info.seed, device=self._device, max_side=self.config.max_side,
            min_side=self._min_side, adapt_scale=float(self.config.adapt_scale),
            augment=Augment(copies=self.config.aug_copies) if self.config.augment else None,
            balanced=self._balanced(), head_lr_mult=self._head_lr_mult(),
            freeze=self.config.freeze)

    def pseudo_labels(self) -> list[np.ndarray]:
        """The last teach's pseudo-labels, one uint8 (H, W) per teaching frame: 0 negative,
        1 positive, 255 ignored (continuous: the soft target > 0.5, nothing ignored)."""
        return [lab.copy() for lab in self._labels]

    def segment(self, frame: np.ndarray) -> np.ndarray:
        from baselines.motadapt.adapt import student_prob

        return student_prob(self._student, frame, self._device, self.config.max_side,
                            self._min_side)


class MotAdaptContinuous(_MotAdapt):
    """MotAdapt-1: the student adapted to the teacher's normalised probability (soft target)."""

    name = "motadapt-continuous"
    description = "MotAdapt-1: student adapted on continuous teacher pseudo-labels"
    discrete = False


class MotAdaptDiscrete(_MotAdapt):
    """MotAdapt-2: the student adapted to confident positives / distant negatives."""

    name = "motadapt-discrete"
    description = "MotAdapt-2: student adapted on discrete teacher pseudo-labels"
    discrete = True
