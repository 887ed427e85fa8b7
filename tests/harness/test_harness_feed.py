"""Frames fed to a segmenter: read ahead on a pool, handed over in feed order however
the reads finish, at most PREFETCH ahead, each output paired with its own frame."""

from __future__ import annotations

import random
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
import pytest

from ivos_bench.harness.feed import PREFETCH, SegmentClock, prefetched, read_images, run_sequence
from ivos_bench.segmenter import Segmenter


class _SlowIndex:
    """Frame i is a 2x3 image filled with i, read after a random delay (so that readers
    finish out of order); records which thread read each frame and how many reads were
    under way at once."""

    def __init__(self, seed: int = 0) -> None:
        self.rng = random.Random(seed)
        self.lock = threading.Lock()
        self.threads: dict[int, str] = {}
        self.running = 0
        self.most_running = 0
        self.started: list[int] = []

    def image(self, sequence_id: str, frame: int) -> np.ndarray:
        with self.lock:
            self.running += 1
            self.most_running = max(self.most_running, self.running)
            self.started.append(frame)
            delay = self.rng.uniform(0.0, 0.004)
        time.sleep(delay)
        with self.lock:
            self.running -= 1
            self.threads[frame] = threading.current_thread().name
        return np.full((2, 3, 3), frame % 256, np.uint8)


#: Threads of the test pools: several, so that reads finish out of order.
READERS = 3


def test_frames_come_in_feed_order_however_the_readers_finish() -> None:
    idx = _SlowIndex()
    feed = [5, 0, 3, 9, 1, 2, 8, 7, 4, 6, 11, 10]
    waited = [0.0]
    with ThreadPoolExecutor(READERS) as pool:
        got = [int(img[0, 0, 0]) for img in prefetched(idx, "s", feed, pool, waited)]
    assert got == feed
    assert idx.most_running <= min(READERS, PREFETCH)


def test_no_more_than_prefetch_frames_are_read_ahead() -> None:
    idx = _SlowIndex(1)
    feed = list(range(20))
    with ThreadPoolExecutor(READERS) as pool:
        frames = prefetched(idx, "s", feed, pool, [0.0])
        for taken, img in enumerate(frames, start=1):
            time.sleep(0.002)  # the segmenter's time
            with idx.lock:
                # the frames handed over plus those read or being read ahead
                assert len(idx.started) <= taken + PREFETCH
            assert int(img[0, 0, 0]) == taken - 1


def test_teaching_frames_are_read_in_order() -> None:
    idx = _SlowIndex(2)
    frames = [4, 1, 7, 2, 9, 3]
    with ThreadPoolExecutor(READERS) as pool:
        images = read_images(idx, "s", frames, pool)
        assert [int(img[0, 0, 0]) for img in images] == frames
        assert read_images(idx, "s", [], pool) == []


class _Identity(Segmenter):
    name = "identity-test"

    def segment(self, image: np.ndarray) -> np.ndarray:
        return image[..., 0].astype(np.float32) / 255.0


@pytest.mark.parametrize("ready", [False, True])
def test_run_sequence_pairs_each_frame_with_its_own_output(ready: bool) -> None:
    idx = _SlowIndex(3)
    feed = list(range(10))
    given: dict[int, Any] = {0: np.full((2, 3, 3), 200, np.uint8)} if ready else {}
    clock = SegmentClock()
    seg = _Identity(_Identity.Config())
    with ThreadPoolExecutor(READERS) as pool:
        out = list(run_sequence(seg, idx, "s", feed, clock, pool, given))
    assert [i for i, _, _ in out] == feed
    expected = [200 if ready and i == 0 else i for i in feed]
    assert [round(float(o[0, 0]) * 255) for _, _, o in out] == expected
    assert 0 not in idx.threads if ready else 0 in idx.threads  # a given frame is not read
    assert len(clock.per_frame) == len(feed)
