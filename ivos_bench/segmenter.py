"""The public segmenter interface: what a plugin implements (docs/plugins.md).

A segmenter is a class with a typed ``Config`` dataclass, a ``teach`` step and a
``segment`` step. The harness builds it with ``cls(config)``, calls ``teach`` once per
taught object (or per video in the unsupervised protocol) and then ``segment`` for every
evaluated frame, or ``segment_video`` when the class overrides it.

Frames are ``uint8`` RGB arrays of shape (H, W, 3). ``segment`` returns an (H, W) array:
``bool``/0-1 ``uint8`` (a mask) or ``float`` in [0, 1] (foreground probability; the
harness thresholds it at 0.5).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

#: The benchmark protocols (definitions in splits/, docs/protocols.md).
PROTOCOLS = ("hri", "unsupervised", "semi-supervised")


@dataclass(frozen=True)
class TeachInfo:
    """What the harness tells a segmenter when it teaches it.

    ``protocol`` is one of :data:`PROTOCOLS`; ``sequence_id`` the sequence the frames come
    from; ``frame_indices`` their indices in it; ``instance``/``category`` the taught
    object where the protocol names one (None in ``unsupervised``); ``fps`` the video's
    frame rate; ``dataset`` the index's dataset name (e.g. ``ivos``, ``davis``);
    ``seed`` the run's seed, to be used for any randomness; ``work_dir`` a private folder
    the segmenter may write to (None when it must not); ``extras`` anything else.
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
    - ``protocols``: the protocols it supports (a subset of :data:`PROTOCOLS`);
    - ``Config``: a dataclass of its parameters (``--param key=value``);
    - ``is_oracle``: True for methods that read the ground truth (the leaderboard refuses them).
    """

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    protocols: ClassVar[tuple[str, ...]] = ("hri", "unsupervised", "semi-supervised")
    Config: ClassVar[type] = NoConfig
    is_oracle: ClassVar[bool] = False

    def __init__(self, config: Any = None) -> None:
        self.config = self.Config() if config is None else config

    def teach(self, frames: Sequence[np.ndarray], masks: Sequence[np.ndarray] | None = None,
              info: TeachInfo | None = None) -> None:
        """Learn the object from ``frames`` (RGB uint8 HxWx3). ``masks`` (bool HxW, one per
        frame) are given only in the ``semi-supervised`` protocol. Called before any
        ``segment`` of the object; may be called again for the next object."""

    def segment(self, frame: np.ndarray) -> np.ndarray:
        """Return the (H, W) foreground probability in [0, 1] or mask of ``frame``."""
        raise NotImplementedError

    def segment_video(self, frames: Iterable[np.ndarray]) -> Iterator[np.ndarray]:
        """Segment consecutive frames of one sequence, in order. The default calls
        ``segment`` per frame; methods that need temporal context override this."""
        for frame in frames:
            yield self.segment(frame)

    def uses_video_context(self) -> bool:
        """True when the class overrides ``segment_video``."""
        return type(self).segment_video is not Segmenter.segment_video

    @classmethod
    def config_fields(cls) -> list[dataclasses.Field[Any]]:
        """The fields of ``Config`` (for ``--param`` parsing and ``segmenters --help``)."""
        return list(dataclasses.fields(cls.Config))
