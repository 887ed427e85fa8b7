"""Frame sources and the bounded capture queue of ``ivos-bench live``."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np
import pytest
from clip import make_clip

from ivos_bench.errors import IvosError
from ivos_bench.live.source import Capture, Frame, FrameSource, open_source


class Counter(FrameSource):
    """``n`` 4x4 frames whose pixels hold their index; ``closed`` once closed."""

    def __init__(self, n: int, fps: float = 200.0) -> None:
        self.n, self.fps, self.size, self.i, self.closed = n, fps, (4, 4), 0, False
        self.name = "counter"

    def read(self) -> np.ndarray | None:
        if self.i >= self.n:
            return None
        self.i += 1
        return np.full((4, 4, 3), self.i - 1, np.uint8)

    def close(self) -> None:
        self.closed = True


def _drain(cap: Capture, delay: float = 0.0) -> list[Frame]:
    got = []
    while not cap.finished:
        frame = cap.get(0.05)
        if frame is not None:
            assert cap.queued <= cap.maxsize
            got.append(frame)
            time.sleep(delay)
    return got


def test_a_slow_consumer_gets_the_newest_frames_and_the_rest_are_counted_dropped() -> None:
    src = Counter(60)
    with Capture(src, maxsize=2, pace=True) as cap:
        got = _drain(cap, delay=0.02)  # 50 frames/s against 200
    idx = [f.index for f in got]
    assert idx == sorted(idx) and idx[-1] == 59  # in order; the last frame is never lost
    assert cap.stats.dropped > 0 and cap.stats.max_queued <= 2
    assert cap.stats.dropped + len(got) == cap.stats.read == 60
    assert all(int(f.rgb[0, 0, 0]) == f.index for f in got)
    assert [f.source_time_s for f in got] == [f.index / 200.0 for f in got]
    assert src.closed


def test_unpaced_capture_waits_for_room_and_drops_nothing() -> None:
    with Capture(Counter(40), maxsize=1, pace=False) as cap:
        got = _drain(cap, delay=0.002)
    assert [f.index for f in got] == list(range(40)) and cap.stats.dropped == 0


def test_paced_capture_delivers_at_the_source_rate() -> None:
    with Capture(Counter(10, fps=50.0), maxsize=4, pace=True) as cap:
        t0 = time.monotonic()
        got = _drain(cap)
        elapsed = time.monotonic() - t0
    assert len(got) == 10 and elapsed >= 9 / 50.0 * 0.9


def test_max_frames_and_duration_end_the_capture() -> None:
    with Capture(Counter(100), maxsize=200, pace=False, max_frames=7) as cap:
        assert len(_drain(cap)) == 7
    with Capture(Counter(100, fps=10.0), maxsize=200, pace=False, duration_s=1.0) as cap:
        assert [f.index for f in _drain(cap)] == list(range(10))  # source time < 1 s


def test_stop_joins_the_reader_even_while_it_waits() -> None:
    cap = Capture(Counter(10**6), maxsize=1, pace=False).start()
    time.sleep(0.05)
    cap.stop()
    assert not any(t.name == "ivos-live-capture" for t in threading.enumerate())


def test_folder_source_natural_order_and_a_bad_frame_names_the_file(tmp_path: Path) -> None:
    clip = make_clip(tmp_path / "frames", num_frames=12, width=32, height=24)
    src = open_source(str(clip.path), fps=12)
    assert (src.size, src.fps) == ((32, 24), 12.0)
    frames = [src.read() for _ in range(12)]
    assert all(np.array_equal(a, b) for a, b in zip(frames, clip.frames, strict=True))
    assert src.read() is None
    import cv2

    cv2.imwrite(str(clip.path / "frame_5.png"), np.zeros((10, 10, 3), np.uint8))
    with (Capture(open_source(str(clip.path)), maxsize=20, pace=False) as cap,
          pytest.raises(IvosError, match=r"frame_5\.png.*the folder's first is 32x24")):
        _drain(cap)


def test_video_file_source_reads_size_fps_and_all_frames(tmp_path: Path) -> None:
    clip = make_clip(tmp_path / "c.avi", num_frames=20, width=64, height=48, fps=12.0)
    src = open_source(str(clip.path))
    assert (src.size, src.fps, src.live) == ((64, 48), 12.0, False)
    n = 0
    while (f := src.read()) is not None:
        assert f.shape == (48, 64, 3) and f.dtype == np.uint8
        assert np.abs(f.astype(int) - clip.frames[n]).mean() < 12  # JPEG loss only; RGB order
        n += 1
    assert n == 20
