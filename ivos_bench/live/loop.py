"""One live teaching session (docs/live.md): teach a segmenter from the first frames of a
capture, in a background thread while frames keep being shown, then segment every frame
as it arrives; count, time and hand each frame to the viewer and the recorder.

Phases of a shown frame: ``teach`` (collected for ``teach``: the first ``teach_frames``
frames, or those of the first ``teach_seconds`` of source time), ``adapt`` (shown while
``teach`` runs, not segmented) and ``segment``. Latency is capture to validated result, in
seconds; throughput the segmented frames of the trailing second.
"""

from __future__ import annotations

import tempfile
import threading
import time
from collections import deque
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ivos_bench.errors import IvosError
from ivos_bench.harness.outputs import OutputError, validate
from ivos_bench.live.source import Capture, Frame
from ivos_bench.segmenter import Segmenter, TeachInfo

TEACH, ADAPT, SEGMENT = "teach", "adapt", "segment"


class Viewer(Protocol):
    """Where a session shows its frames (:class:`ivos_bench.live.rerun_log.LiveLog`)."""

    def frame(self, frame: Frame, phase: str, queued: int, dropped: int) -> None: ...

    def result(self, frame: Frame, q: np.ndarray, fg: np.ndarray, latency_s: float,
               throughput: float) -> None: ...

    def pseudo_labels(self, frames: list[Frame], labels: list[np.ndarray]) -> None: ...

    def event(self, frame_index: int, text: str) -> None: ...


class Recorder(Protocol):
    """What a session records into (:class:`ivos_bench.live.record.SessionRecorder`)."""

    def add_frame(self, rgb: np.ndarray) -> int: ...

    def add_mask(self, frame_index: int, mask: np.ndarray) -> None: ...


@dataclass(frozen=True)
class TeachPlan:
    """Which first frames teach: ``frames`` (a count) or ``seconds`` (of source time)."""

    frames: int | None = None
    seconds: float | None = None

    def __post_init__(self) -> None:
        if (self.frames is None) == (self.seconds is None):
            raise IvosError("give the teaching phase as a number of frames or of seconds")
        if self.frames is not None and self.frames < 1:
            raise IvosError(f"--teach-frames must be at least 1, got {self.frames}")
        if self.seconds is not None and not self.seconds > 0:
            raise IvosError(f"--teach-seconds must be positive, got {self.seconds}")

    def wants(self, frame: Frame, collected: int) -> bool:
        """Whether ``frame`` (after ``collected`` teaching frames) is a teaching frame."""
        if self.frames is not None:
            return collected < self.frames
        assert self.seconds is not None
        return frame.source_time_s < self.seconds


@dataclass
class LiveStats:
    """What a session did. Counts are frames; times seconds."""

    read: int = 0
    dropped: int = 0
    max_queued: int = 0
    shown: int = 0
    teaching: int = 0
    adapting: int = 0
    segmented: int = 0
    pseudo_labels: int = 0
    teach_s: float | None = None
    segment_s: float = 0.0
    latencies_s: list[float] = field(default_factory=list)
    stopped: bool = False

    @property
    def fps(self) -> float:
        """Sustained segmentation throughput: segmented frames per second of the
        segmentation phase (0 before it)."""
        return self.segmented / self.segment_s if self.segment_s > 0 else 0.0

    def latency_ms(self, q: float) -> float | None:
        """The ``q`` quantile (0.5 median, 0.95 p95) of the per-frame latency, in ms."""
        if not self.latencies_s:
            return None
        return 1000.0 * float(np.quantile(np.asarray(self.latencies_s), q))

    def summary(self) -> str:
        """The end-of-session lines (stderr)."""
        lines = [f"frames: read {self.read}, shown {self.shown} (teaching {self.teaching}, "
                 f"while adapting {self.adapting}, segmented {self.segmented}), dropped "
                 f"{self.dropped} (queue peak {self.max_queued})"]
        if self.teach_s is not None:
            lines.append(f"adaptation: {self.teach_s:.2f} s on {self.teaching} frames "
                         f"({self.pseudo_labels} pseudo-labels)")
        med, p95 = self.latency_ms(0.5), self.latency_ms(0.95)
        if med is not None and p95 is not None:
            lines.append(f"segmentation: {self.fps:.1f} frames/s, latency median {med:.0f} ms, "
                         f"p95 {p95:.0f} ms (capture to result)")
        return "\n".join(lines)


class _Teacher:
    """``seg.teach`` in a background thread; :meth:`finish` joins it and re-raises."""

    def __init__(self, seg: Segmenter, frames: list[np.ndarray], info: TeachInfo) -> None:
        self._seg, self._frames, self._info = seg, frames, info
        self.error: BaseException | None = None
        self.seconds = 0.0
        self._thread = threading.Thread(target=self._run, name="ivos-live-teach", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        t0 = time.perf_counter()
        try:
            self._seg.teach(self._frames, None, self._info)
        except BaseException as exc:  # re-raised by finish() in the session's thread
            self.error = exc
        self.seconds = time.perf_counter() - t0

    @property
    def done(self) -> bool:
        return not self._thread.is_alive()

    def join(self) -> None:
        self._thread.join()

    def finish(self, name: str) -> float:
        self._thread.join()
        if self.error is not None:
            exc = self.error
            if isinstance(exc, IvosError):
                raise exc
            raise IvosError(f"segmenter {name}: teach failed: {type(exc).__name__}: {exc}")
        return self.seconds


@dataclass
class LiveSession:
    """A session: ``seg`` (built, not taught) over ``capture`` (not started).

    ``sequence_id`` names the stream in ``TeachInfo`` (``live/<instance>``); ``viewer`` and
    ``recorder`` are optional; ``wait_for_teach`` takes no frame while ``teach`` runs (an
    unpaced file: every frame after the teaching ones is segmented); ``stop`` ends the
    session when set (Ctrl-C), after the frame in hand. :meth:`run` returns the :class:`LiveStats`.
    """

    seg: Segmenter
    capture: Capture
    plan: TeachPlan
    sequence_id: str
    name: str = ""
    instance: str | None = None
    category: str | None = None
    seed: int = 0
    wait_for_teach: bool = False
    viewer: Viewer | None = None
    recorder: Recorder | None = None
    stop: threading.Event = field(default_factory=threading.Event)
    stats: LiveStats = field(default_factory=LiveStats)
    _teacher: _Teacher | None = field(default=None, init=False, repr=False)

    def _frames(self) -> Iterator[Frame]:
        """Captured frames until the source ends or ``stop`` is set (no busy wait)."""
        while not self.stop.is_set():
            frame = self.capture.get(0.1)
            if frame is None:
                if self.capture.finished:
                    return
                continue
            yield frame

    def _show(self, frame: Frame, phase: str) -> int | None:
        s, c = self.stats, self.capture.stats
        s.shown += 1
        s.read, s.dropped, s.max_queued = c.read, c.dropped, c.max_queued
        if self.viewer is not None:
            self.viewer.frame(frame, phase, self.capture.queued, c.dropped)
        return self.recorder.add_frame(frame.rgb) if self.recorder is not None else None

    def run(self) -> LiveStats:
        """Run to the end of the source or ``stop``; the capture is stopped (its thread
        joined) and a running ``teach`` finished before returning."""
        with self.capture, tempfile.TemporaryDirectory(prefix="ivos-live-") as work:
            try:
                self._run(work)
            finally:
                self.capture.stop()
                if self._teacher is not None:  # an error while adapting: still joined
                    self._teacher.join()
                c = self.capture.stats
                self.stats.read, self.stats.dropped = c.read, c.dropped
                self.stats.max_queued = c.max_queued
                self.stats.stopped = self.stop.is_set()
        return self.stats

    def _start_teach(self, taught: list[Frame], fps: float, work: str) -> _Teacher:
        info = TeachInfo(protocol="hri", sequence_id=self.sequence_id,
                         frame_indices=tuple(f.index for f in taught), instance=self.instance,
                         category=self.category, fps=fps, dataset="live", seed=self.seed,
                         work_dir=work)
        if self.viewer is not None:
            self.viewer.event(taught[-1].index, f"adapting on {len(taught)} frames")
        self._teacher = _Teacher(self.seg, [f.rgb for f in taught], info)
        return self._teacher

    def _end_teach(self, teacher: _Teacher, taught: list[Frame], at: int) -> None:
        self.stats.teach_s = teacher.finish(self.name)
        labels = self.seg.pseudo_labels()
        if labels is not None:
            labels = [np.asarray(lab) for lab in labels]
            self.stats.pseudo_labels = len(labels)
            if self.viewer is not None and labels:
                self.viewer.pseudo_labels(taught[:len(labels)], labels)
        if self.viewer is not None:
            self.viewer.event(at, f"adapted in {self.stats.teach_s:.2f} s")

    def _run(self, work: str) -> None:
        frames = self._frames()
        taught: list[Frame] = []
        teacher: _Teacher | None = None
        first: Frame | None = None
        fps = self.capture.source.fps
        for frame in frames:
            if teacher is None and self.plan.wants(frame, len(taught)):
                taught.append(frame)
                self.stats.teaching += 1
                self._show(frame, TEACH)
                continue
            if teacher is None:
                teacher = self._start_teach(taught, fps, work)
                if self.wait_for_teach:
                    teacher.finish(self.name)
            if teacher.done:
                first = frame
                break
            self.stats.adapting += 1
            self._show(frame, ADAPT)
        if teacher is None:
            if not taught or self.stop.is_set():
                return
            teacher = self._start_teach(taught, fps, work)  # the source ended while teaching
        self._end_teach(teacher, taught, first.index if first else taught[-1].index)
        if first is None or self.stop.is_set():
            return
        self._segment(first, frames)

    def _segment(self, first: Frame, rest: Iterator[Frame]) -> None:
        shape = (first.rgb.shape[0], first.rgb.shape[1])
        pending: deque[tuple[Frame, int | None]] = deque()
        done_times: deque[float] = deque()

        def feed() -> Iterator[np.ndarray]:
            for frame in _chain(first, rest):
                pending.append((frame, self._show(frame, SEGMENT)))
                yield frame.rgb

        self.seg.begin_sequence(self.sequence_id, ())  # a live stream: indices not known
        t0 = time.monotonic()
        try:
            for out in self.seg.segment_video(feed()):
                if not pending:
                    raise IvosError(f"segmenter {self.name}: segment_video yielded more "
                                    "results than frames")
                frame, rec_index = pending.popleft()
                try:
                    result = validate(out, shape)
                except OutputError as exc:
                    raise IvosError(f"segmenter {self.name}: source frame {frame.index}: "
                                    f"{exc}") from None
                now = time.monotonic()
                done_times.append(now)
                while done_times and done_times[0] <= now - 1.0:
                    done_times.popleft()
                latency = now - frame.captured
                s = self.stats
                s.segmented += 1
                s.latencies_s.append(latency)
                s.segment_s = now - t0
                if self.viewer is not None:
                    self.viewer.result(frame, result.q(), result.fg, latency,
                                       float(len(done_times)))
                if self.recorder is not None and rec_index is not None:
                    self.recorder.add_mask(rec_index, result.fg)
        except (IvosError, KeyboardInterrupt):
            raise
        except Exception as exc:
            raise IvosError(f"segmenter {self.name}: segment failed: {type(exc).__name__}: "
                            f"{exc}") from exc


def live_params(cls: type[Segmenter], given: Mapping[str, str]) -> dict[str, str]:
    """The ``--param`` values a live session builds ``cls`` with: its ``live_params``,
    overridden by the user's ``given`` ones (``key: "value"``)."""
    return {**cls.live_params, **given}


def _chain(first: Frame, rest: Iterator[Frame]) -> Iterator[Frame]:
    yield first
    yield from rest


__all__ = ["ADAPT", "SEGMENT", "TEACH", "LiveSession", "LiveStats", "Recorder", "TeachPlan",
           "Viewer"]
