"""Frame sources of ``ivos-bench live`` and the capture thread that reads one into a
bounded queue (docs/live.md).

A source is a video file (whatever OpenCV reads), a folder of frames (natural name order)
or a camera index. :class:`Capture` reads it in a thread: paced at the source's fps for
files and folders (as a camera would deliver them) unless ``pace`` is off, into a queue of
at most ``maxsize`` frames that keeps the newest ones: when the consumer is slower, the
oldest queued frame is dropped and counted. Unpaced (``--no-pace``), the reader waits for
room instead, so nothing is dropped and a file is read as fast as it is consumed.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ivos_bench.errors import IvosError
from ivos_bench.naming import natural_key

#: File name endings a frame folder's images may have.
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp")
#: Frame rate assumed when a source does not say (a folder, a file without fps).
DEFAULT_FPS = 30.0


@dataclass(frozen=True)
class Frame:
    """One captured frame: ``index`` its position in the source (0-based, counting dropped
    frames), ``rgb`` (H, W, 3) uint8, ``source_time_s`` its time in the source (index / fps
    for files and folders, seconds since the first frame for a camera), ``captured`` the
    ``time.monotonic()`` at which it was read."""

    index: int
    rgb: np.ndarray
    source_time_s: float
    captured: float


class FrameSource:
    """A source of RGB frames. ``read()`` returns the next (H, W, 3) uint8 frame or None at
    the end; ``fps`` and ``size`` (width, height) are known once opened; ``live`` is True for
    cameras (never paced, timed by the clock)."""

    name: str = ""
    fps: float = DEFAULT_FPS
    size: tuple[int, int] = (0, 0)
    live: bool = False

    def read(self) -> np.ndarray | None:
        raise NotImplementedError

    def close(self) -> None:
        """Release the device or file (idempotent)."""


def _to_rgb(bgr: np.ndarray, where: str) -> np.ndarray:
    import cv2

    if bgr.ndim == 2:
        return np.ascontiguousarray(cv2.cvtColor(bgr, cv2.COLOR_GRAY2RGB))
    if bgr.ndim == 3 and bgr.shape[2] == 4:
        return np.ascontiguousarray(cv2.cvtColor(bgr, cv2.COLOR_BGRA2RGB))
    if bgr.ndim == 3 and bgr.shape[2] == 3:
        return np.ascontiguousarray(bgr[..., ::-1])
    raise IvosError(f"unsupported frame shape {bgr.shape}", file=where)


class _CvSource(FrameSource):
    """A cv2.VideoCapture (a file or a camera); the first frame is read on open."""

    def __init__(self, cap: Any, name: str, live: bool) -> None:
        import cv2

        self._cap, self.name, self.live = cap, name, live
        ok, first = cap.read()
        if not ok or first is None:
            cap.release()
            raise IvosError("cannot read a frame from this source", file=name)
        self._first: np.ndarray | None = _to_rgb(first, name)
        fps = float(cap.get(cv2.CAP_PROP_FPS) or 0.0)
        self.fps = fps if np.isfinite(fps) and 0 < fps <= 1000 else DEFAULT_FPS
        self.size = (int(self._first.shape[1]), int(self._first.shape[0]))

    def read(self) -> np.ndarray | None:
        if self._first is not None:
            frame, self._first = self._first, None
            return frame
        ok, bgr = self._cap.read()
        if not ok or bgr is None:
            return None
        rgb = _to_rgb(bgr, self.name)
        if (rgb.shape[1], rgb.shape[0]) != self.size:
            raise IvosError(f"frame size changed from {self.size} to "
                            f"{(rgb.shape[1], rgb.shape[0])}", file=self.name)
        return rgb

    def close(self) -> None:
        self._cap.release()


class FolderSource(FrameSource):
    """The images of a folder, sorted by natural name order (``frame_2`` before
    ``frame_10``); all must have the first one's size."""

    def __init__(self, folder: Path, fps: float | None = None) -> None:
        self.name = str(folder)
        self._files = sorted((p for p in folder.iterdir()
                              if p.is_file() and p.suffix.lower() in IMAGE_SUFFIXES),
                             key=lambda p: natural_key(p.name))
        if not self._files:
            raise IvosError("no image files (" + " ".join(IMAGE_SUFFIXES) + ") in the folder",
                            file=folder)
        self.fps = float(fps) if fps else DEFAULT_FPS
        self._pos = 0
        first = self._load(self._files[0])
        self._first: np.ndarray | None = first
        self.size = (int(first.shape[1]), int(first.shape[0]))

    @staticmethod
    def _load(path: Path) -> np.ndarray:
        import cv2

        bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if bgr is None:
            raise IvosError("cannot read this image", file=path)
        return _to_rgb(bgr, str(path))

    def read(self) -> np.ndarray | None:
        if self._first is not None:
            frame, self._first = self._first, None
            self._pos = 1
            return frame
        if self._pos >= len(self._files):
            return None
        path = self._files[self._pos]
        self._pos += 1
        rgb = self._load(path)
        if (rgb.shape[1], rgb.shape[0]) != self.size:
            raise IvosError(f"image is {rgb.shape[1]}x{rgb.shape[0]}, the folder's first is "
                            f"{self.size[0]}x{self.size[1]}", file=path)
        return rgb


def open_source(src: str, fps: float | None = None) -> FrameSource:
    """Open SRC: an integer is a camera index, a folder a frame folder, anything else a
    video file. ``fps`` overrides the source's frame rate (a folder has none: 30). Raises
    :class:`IvosError` naming SRC when it cannot be opened or read."""
    import cv2

    text = src.strip()
    if text.lstrip("-").isdigit():
        level = cv2.utils.logging.getLogLevel()
        cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_ERROR)  # our error instead
        try:
            cap = cv2.VideoCapture(int(text))
        finally:
            cv2.utils.logging.setLogLevel(level)
        if not cap.isOpened():
            cap.release()
            raise IvosError(f"cannot open camera {text} (no such device here?)",
                            file=f"camera {text}")
        source: FrameSource = _CvSource(cap, f"camera {text}", live=True)
    else:
        path = Path(text).expanduser()
        if path.is_dir():
            source = FolderSource(path, fps)
        elif not path.exists():
            raise IvosError("no such file or folder", file=path)
        else:
            cap = cv2.VideoCapture(str(path))
            if not cap.isOpened():
                cap.release()
                raise IvosError("OpenCV cannot open this video", file=path)
            source = _CvSource(cap, str(path), live=False)
    if fps:
        source.fps = float(fps)
    return source


@dataclass
class CaptureStats:
    """Counts of a capture: ``read`` frames from the source, ``dropped`` of them (oldest
    queued frames replaced by newer ones), ``max_queued`` the highest queue length seen."""

    read: int = 0
    dropped: int = 0
    max_queued: int = 0


class Capture:
    """Read ``source`` in a thread into a bounded queue of at most ``maxsize`` frames.

    ``pace``: deliver frames at the source's fps (files and folders; cameras are always
    real time) and, when the queue is full, drop its oldest frame; unpaced, the reader
    waits for room instead (no drop). ``max_frames`` and ``duration_s`` (source time) end
    the capture early. Use as a context manager, or :meth:`start` then :meth:`stop`
    (joins the thread, closes the source). Errors of the reading thread are raised by
    :meth:`get`.
    """

    def __init__(self, source: FrameSource, maxsize: int = 4, *, pace: bool = True,
                 max_frames: int | None = None, duration_s: float | None = None) -> None:
        if maxsize < 1:
            raise IvosError(f"the queue needs room for at least one frame, got {maxsize}")
        self.source, self.maxsize = source, int(maxsize)
        self.pace = pace and not source.live
        self.max_frames, self.duration_s = max_frames, duration_s
        self.stats = CaptureStats()
        self._queue: deque[Frame] = deque()
        self._cond = threading.Condition()
        self._stop = threading.Event()
        self._done = False
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="ivos-live-capture",
                                        daemon=True)

    def start(self) -> Capture:
        self._thread.start()
        return self

    def __enter__(self) -> Capture:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def _put(self, frame: Frame) -> None:
        with self._cond:
            if not self.pace:
                while len(self._queue) >= self.maxsize and not self._stop.is_set():
                    self._cond.wait(0.1)
            elif len(self._queue) >= self.maxsize:
                self._queue.popleft()
                self.stats.dropped += 1
            self._queue.append(frame)
            self.stats.max_queued = max(self.stats.max_queued, len(self._queue))
            self._cond.notify_all()

    def _run(self) -> None:
        t0: float | None = None
        try:
            i = 0
            while not self._stop.is_set():
                if self.max_frames is not None and i >= self.max_frames:
                    break
                if self.pace and t0 is not None:  # wait for this frame's time
                    delay = t0 + i / self.source.fps - time.monotonic()
                    if delay > 0 and self._stop.wait(delay):
                        break
                rgb = self.source.read()
                now = time.monotonic()
                if rgb is None:
                    break
                t0 = now if t0 is None else t0
                t_src = (now - t0) if self.source.live else i / self.source.fps
                if self.duration_s is not None and t_src >= self.duration_s:
                    break
                self.stats.read += 1
                self._put(Frame(i, rgb, t_src, now))
                i += 1
        except BaseException as exc:  # raised again by get() in the consumer
            self._error = exc
        finally:
            with self._cond:
                self._done = True
                self._cond.notify_all()

    def get(self, timeout: float = 0.1) -> Frame | None:
        """The oldest queued frame, waiting up to ``timeout`` seconds; None when there is
        none yet (see :attr:`finished`). Raises the reading thread's error once the queue
        is drained."""
        with self._cond:
            if not self._queue and not self._done:
                self._cond.wait(timeout)
            if self._queue:
                frame = self._queue.popleft()
                self._cond.notify_all()
                return frame
            if self._done and self._error is not None:
                error, self._error = self._error, None
                raise error
            return None

    @property
    def queued(self) -> int:
        """Frames waiting in the queue now (never more than ``maxsize``)."""
        with self._cond:
            return len(self._queue)

    @property
    def finished(self) -> bool:
        """True once the source is exhausted (or stopped) and every frame was taken."""
        with self._cond:
            return self._done and not self._queue and self._error is None

    def stop(self) -> None:
        """Stop reading, join the thread and close the source (idempotent)."""
        self._stop.set()
        with self._cond:
            self._cond.notify_all()
        if self._thread.is_alive():
            self._thread.join()
        self.source.close()
