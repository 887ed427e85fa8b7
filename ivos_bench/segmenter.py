"""The public segmenter interface: what a plugin implements (docs/plugins.md).

A segmenter is a class with a typed ``Config`` dataclass, a ``teach`` step and a
``segment`` step. The harness builds a fresh instance with ``cls(config)`` for every
teaching unit (one taught object in ``hri``/``semi-supervised``, one video in
``unsupervised``), calls ``teach`` once, then, for every evaluated sequence,
``begin_sequence`` followed by ``segment`` per scored frame, or ``segment_video`` over the
sequence's frames when the class overrides it.

Frames are ``uint8`` RGB arrays of shape (H, W, 3). ``segment`` returns an (H, W) array:
a foreground probability (float in [0, 1]) or a mask (bool, integers 0/1, or uint8 0/255).
The harness quantises it to ``round(255 * p)`` and counts ``p >= 0.5`` as foreground.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from ivos_bench.vocab import PROTOCOLS

__all__ = ["ORACLE_KEY", "PROTOCOLS", "NoConfig", "Segmenter", "TeachInfo"]

#: Key of ``TeachInfo.extras`` under which oracle segmenters (``is_oracle = True``) get
#: ground-truth access: a callable ``oracle(sequence_id, frame_index) -> bool (H, W)``, the
#: mask of the object the unit is about. Never given to other segmenters.
ORACLE_KEY = "oracle"


@dataclass(frozen=True)
class TeachInfo:
    """What the harness tells a segmenter when it teaches it.

    ``protocol`` is one of :data:`PROTOCOLS`; ``sequence_id`` the sequence the frames come
    from; ``frame_indices`` their indices in it; ``instance``/``category`` the taught
    object where the protocol names one (None in ``unsupervised``); ``fps`` the video's
    frame rate; ``dataset`` the index's dataset name (e.g. ``ivos``, ``davis``);
    ``seed`` the unit's seed (derived from the run's seed and the unit), to be used for any
    randomness; ``work_dir`` a private scratch folder, deleted after the unit (None when
    it must not write); ``extras`` anything else (:data:`ORACLE_KEY` for oracles).
    """

    protocol: str
    sequence_id: str
    frame_indices: tuple[int, ...] = ()
    instance: str | None = None
    category: str | None = None
    fps: float = 30.0
    dataset: str = "ivos"
    seed: int = 0
    work_dir: str | None = None
    extras: dict[str, Any] = field(default_factory=dict)


@dataclass
class NoConfig:
    """Config of a segmenter without parameters."""


class Segmenter:
    """Base class of every segmenter. Subclass it and override ``teach`` and ``segment``.

    Class attributes a subclass sets:
    - ``name``: the short name shown by ``ivos-bench segmenters``;
    - ``description``: one line;
    - ``protocols``: the protocols it supports (a subset of :data:`PROTOCOLS`); the harness
      refuses to run any other;
    - ``Config``: a dataclass of its parameters (``--param key=value``); field types
      ``int float bool str``, ``Literal[...]``, an ``Enum``, ``tuple[...]`` or ``X | None``;
      ``field(metadata={"help": "..."})`` documents a field;
    - ``is_oracle``: True for methods that read the ground truth (through
      ``info.extras[ORACLE_KEY]``); the leaderboard refuses them;
    - ``live_params``: ``Config`` values (``key: "value"``, as ``--param`` takes them) that
      ``ivos-bench live`` uses unless the user gives the key: settings that trade a
      little accuracy for a live session's seconds (docs/live.md).
    """

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    protocols: ClassVar[tuple[str, ...]] = PROTOCOLS
    Config: ClassVar[type] = NoConfig
    is_oracle: ClassVar[bool] = False
    live_params: ClassVar[Mapping[str, str]] = {}

    def __init__(self, config: Any = None) -> None:
        self.config = self.Config() if config is None else config

    def teach(self, frames: Sequence[np.ndarray], masks: Sequence[np.ndarray] | None = None,
              info: TeachInfo | None = None) -> None:
        """Learn the object from ``frames`` (RGB uint8 HxWx3). ``masks`` (bool HxW, one per
        frame) are given only in the ``semi-supervised`` protocol. Called once, before any
        ``segment``."""

    def begin_sequence(self, sequence_id: str, frame_indices: Sequence[int]) -> None:
        """Called before the frames of each evaluated sequence: ``frame_indices`` are the
        indices of the frames ``segment``/``segment_video`` will get next, in that order.
        The default does nothing; override it to reset per-video state."""

    def segment(self, frame: np.ndarray) -> np.ndarray:
        """Return the (H, W) foreground probability in [0, 1] or mask of ``frame``."""
        raise NotImplementedError

    def segment_video(self, frames: Iterable[np.ndarray]) -> Iterator[np.ndarray]:
        """Segment consecutive frames of one sequence, in order, yielding one result per
        frame. The default calls ``segment`` per frame; methods that need temporal context
        override this (the harness then feeds every frame of the sequence up to the last
        scored one, teaching frames excluded)."""
        for frame in frames:
            yield self.segment(frame)

    def pseudo_labels(self) -> list[np.ndarray] | None:
        """Optional: after ``teach``, the pseudo-labels made for the teaching frames, one
        uint8 (H, W) per frame (0 negative, 1 positive, 255 ignored); None when the method
        makes none. Written by ``ivos-bench run --save-pseudo-labels``."""
        return None

    def uses_video_context(self) -> bool:
        """True when the class overrides ``segment_video``."""
        return type(self).segment_video is not Segmenter.segment_video
