"""Feeding one sequence's frames to a segmenter: frames read ahead on a helper thread,
the segmenter's own time measured per frame, ``segment_video`` held to one result per
frame."""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any

import numpy as np

from ivos_bench.harness.outputs import OutputError
from ivos_bench.segmenter import Segmenter

#: Frames read ahead of the segmenter.
PREFETCH = 2


class SegmentClock:
    """The segmenter's time per output frame (seconds), frame reading excluded."""

    def __init__(self) -> None:
        self.per_frame: list[float] = []


def read_images(idx: Any, sequence_id: str, frames: list[int], pool: ThreadPoolExecutor
                ) -> list[np.ndarray]:
    """The images of ``frames``, all but the last read on ``pool`` while this thread reads
    the last (a unit's teaching frames, before its pipeline runs)."""
    pending = [pool.submit(idx.image, sequence_id, i) for i in frames[:-1]]
    last = [idx.image(sequence_id, frames[-1])] if frames else []
    return [f.result() for f in pending] + last


def prefetched(idx: Any, sequence_id: str, feed: list[int], pool: ThreadPoolExecutor,
               load_time: list[float], ready: dict[int, np.ndarray] | None = None
               ) -> Iterator[np.ndarray]:
    """The images of ``feed`` in order, read :data:`PREFETCH` ahead on ``pool``; the time
    spent waiting for them is added to ``load_time[0]``. ``ready``: frame -> image already
    read (the teaching frames), taken out of it instead of being read again."""
    ready = {} if ready is None else ready
    ahead: deque[Future[np.ndarray]] = deque()

    def submit(i: int) -> None:
        got = ready.pop(i, None)
        if got is None:
            ahead.append(pool.submit(idx.image, sequence_id, i))
        else:
            done: Future[np.ndarray] = Future()
            done.set_result(got)
            ahead.append(done)

    nxt = 0
    while nxt < len(feed) and len(ahead) < PREFETCH:
        submit(feed[nxt])
        nxt += 1
    try:
        while ahead:
            t0 = time.perf_counter()
            image = ahead.popleft().result()
            load_time[0] += time.perf_counter() - t0
            if nxt < len(feed):
                submit(feed[nxt])
                nxt += 1
            yield image
    finally:
        for f in ahead:
            f.cancel()


def run_sequence(seg: Segmenter, idx: Any, sequence_id: str, feed: list[int],
                 clock: SegmentClock, pool: ThreadPoolExecutor,
                 ready: dict[int, np.ndarray] | None = None
                 ) -> Iterator[tuple[int, tuple[int, int], Any]]:
    """Yield (frame_index, (H, W), output) for every frame of ``feed``, timing only the
    segmenter (frames are read ahead on ``pool``; ``ready``: frame -> image already read,
    used up). Raises OutputError when ``segment_video`` yields more or fewer results than
    frames."""
    seg.begin_sequence(sequence_id, list(feed))
    load_time = [0.0]
    if not seg.uses_video_context():
        for i, image in zip(feed, prefetched(idx, sequence_id, feed, pool, load_time, ready),
                            strict=True):
            t0 = time.perf_counter()
            out = seg.segment(image)
            clock.per_frame.append(time.perf_counter() - t0)
            yield i, image.shape[:2], out
        return
    shapes: list[tuple[int, int]] = []

    def frames() -> Iterator[np.ndarray]:
        for image in prefetched(idx, sequence_id, feed, pool, load_time, ready):
            shapes.append(image.shape[:2])
            yield image

    produced = 0
    gen = iter(seg.segment_video(frames()))
    while True:
        load_time[0] = 0.0
        t0 = time.perf_counter()
        try:
            out = next(gen)
        except StopIteration:
            break
        clock.per_frame.append(time.perf_counter() - t0 - load_time[0])
        if produced >= len(feed):
            raise OutputError(f"segment_video yielded more than the {len(feed)} frames it got")
        yield feed[produced], shapes[min(produced, len(shapes) - 1)], out
        produced += 1
    if produced < len(feed):
        raise OutputError(f"segment_video yielded {produced} results for {len(feed)} frames")
