"""Rerun logging of a live session: entities, blueprint and the stream (docs/live.md).

Entities (all under ``/live``), on the ``frame`` (source frame index) and ``time`` (source
seconds) timelines:

==========================  =================================================================
``image``                   every shown frame (JPEG-compressed ``rr.Image``)
``pseudo_labels``           the teacher's pseudo-labels of the teaching frames (segmentation)
``prediction``              the foreground (p >= 0.5) of each segmented frame (segmentation)
``probability``             its quantised probability ``round(255 p)`` (grey ``rr.Image``)
``stats/latency_ms``        capture to result, per segmented frame
``stats/throughput_fps``    segmented frames of the trailing second
``stats/dropped``           frames dropped so far (every shown frame)
``stats/queued``            frames waiting in the capture queue (every shown frame)
``events``                  phase changes (``rr.TextLog``)
==========================  =================================================================
"""

from __future__ import annotations

import contextlib
import uuid
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from ivos_bench.atomic import atomic_path
from ivos_bench.errors import IvosError
from ivos_bench.live.source import Frame
from ivos_bench.viz import classes as C
from ivos_bench.viz import overlays
from ivos_bench.viz.log import log_annotation_context
from ivos_bench.viz.recording import APPLICATION_ID, can_spawn_viewer

ROOT = "/live"
IMAGE, PSEUDO, PREDICTION, PROBABILITY = (f"{ROOT}/image", f"{ROOT}/pseudo_labels",
                                          f"{ROOT}/prediction", f"{ROOT}/probability")
PREDICTION_OUTLINE = f"{ROOT}/prediction_outline"
LATENCY, THROUGHPUT, DROPPED, QUEUED = (f"{ROOT}/stats/latency_ms",
                                        f"{ROOT}/stats/throughput_fps",
                                        f"{ROOT}/stats/dropped", f"{ROOT}/stats/queued")
EVENTS = f"{ROOT}/events"
#: JPEG quality of the logged frames.
JPEG_QUALITY = 85


def live_blueprint() -> rrb.Blueprint:
    """Frames with the pseudo-labels, the prediction and the probability side by side on
    top; latency, throughput and dropped/queued frames below; the ``frame`` timeline."""
    images = rrb.Horizontal(
        rrb.Spatial2DView(name="camera (teaching: pseudo-labels)", origin=ROOT,
                          contents=[IMAGE, PSEUDO]),
        rrb.Spatial2DView(name="prediction", origin=ROOT,
                          contents=[IMAGE, PREDICTION, PREDICTION_OUTLINE]),
        rrb.Spatial2DView(name="probability", origin=ROOT, contents=[PROBABILITY]))
    series = rrb.Horizontal(
        rrb.TimeSeriesView(name="latency [ms]", origin=LATENCY),
        rrb.TimeSeriesView(name="throughput [frames/s]", origin=THROUGHPUT),
        rrb.TimeSeriesView(name="dropped / queued frames", origin=f"{ROOT}/stats",
                           contents=[DROPPED, QUEUED]),
        rrb.TextLogView(name="events", origin=EVENTS))
    return rrb.Blueprint(rrb.Vertical(images, series, row_shares=[2.0, 1.0], name="live"),
                         rrb.BlueprintPanel(state="hidden"), rrb.SelectionPanel(state="hidden"),
                         rrb.TimePanel(timeline="frame", state="collapsed"))


class LiveLog:
    """Logs a session to ``rec`` as it runs (implements :class:`ivos_bench.live.loop.Viewer`);
    sends the blueprint and the class table on creation."""

    def __init__(self, rec: rr.RecordingStream) -> None:
        self.rec = rec
        classes = [c for c in C.fixed_classes()
                   if c.id in (C.BACKGROUND, C.VOID, C.PSEUDO_NEGATIVE, C.PSEUDO_POSITIVE,
                               C.FOREGROUND)]
        log_annotation_context(rec, ROOT, classes)
        overlays.log_segmentation_style(rec, PREDICTION, "prediction")
        overlays.log_outline_style(rec, PREDICTION_OUTLINE)
        overlays.log_segmentation_style(rec, PSEUDO, "pseudo_labels")
        rec.send_blueprint(live_blueprint())

    def _at(self, frame: Frame) -> None:
        self.rec.set_time("frame", sequence=frame.index)
        self.rec.set_time("time", duration=frame.source_time_s)

    def frame(self, frame: Frame, phase: str, queued: int, dropped: int) -> None:
        """A shown frame (any phase), with the queue length and dropped count."""
        self._at(frame)
        self.rec.log(IMAGE, rr.Image(frame.rgb).compress(jpeg_quality=JPEG_QUALITY))
        self.rec.log(DROPPED, rr.Scalars(float(dropped)))
        self.rec.log(QUEUED, rr.Scalars(float(queued)))
        if phase != "segment":  # no stale prediction while teaching
            self.rec.log(PREDICTION, rr.Clear(recursive=False))
            self.rec.log(PREDICTION_OUTLINE, rr.Clear(recursive=False))
            self.rec.log(PROBABILITY, rr.Clear(recursive=False))

    def result(self, frame: Frame, q: np.ndarray, fg: np.ndarray, latency_s: float,
               throughput: float) -> None:
        """A segmented frame's probability (uint8 0..255), foreground and timings."""
        self._at(frame)
        self.rec.log(PROBABILITY, rr.Image(np.ascontiguousarray(q), color_model="L"))
        mask = fg.astype(np.uint8) * np.uint8(C.FOREGROUND)
        self.rec.log(PREDICTION, rr.SegmentationImage(mask))
        outline = overlays.outline_polygons(mask)
        self.rec.log(PREDICTION_OUTLINE, rr.LineStrips2D([o.strip() for o in outline],
                                                         class_ids=[o.class_id for o in outline]))
        self.rec.log(LATENCY, rr.Scalars(1000.0 * latency_s))
        self.rec.log(THROUGHPUT, rr.Scalars(float(throughput)))

    def pseudo_labels(self, frames: list[Frame], labels: list[np.ndarray]) -> None:
        """Pseudo-labels (uint8: 0 negative, 1 positive, 255 ignored) of the teaching
        frames; the first segmented frame clears them."""
        lut = np.full(256, C.VOID, dtype=np.uint16)
        lut[0], lut[1] = C.PSEUDO_NEGATIVE, C.PSEUDO_POSITIVE
        for frame, lab in zip(frames, labels, strict=False):
            self._at(frame)
            self.rec.log(PSEUDO, rr.SegmentationImage(lut[np.asarray(lab, np.uint8)]))
        if frames:
            self.rec.set_time("frame", sequence=frames[min(len(labels), len(frames)) - 1].index
                              + 1)
            self.rec.log(PSEUDO, rr.Clear(recursive=False))

    def event(self, frame_index: int, text: str) -> None:
        """A phase change at ``frame_index``."""
        self.rec.set_time("frame", sequence=frame_index)
        self.rec.log(EVENTS, rr.TextLog(text))


class LiveStream(contextlib.AbstractContextManager["LiveStream"]):
    """The rerun stream of a session: ``mode`` ``spawn`` (a native viewer), ``connect`` (a
    viewer's gRPC URL, ``target``) or ``save`` (an .rrd file, ``target``: written to a
    temporary sibling and renamed into place on a clean exit, Ctrl-C included).
    :attr:`log` is the :class:`LiveLog`; leaving the block flushes and disconnects."""

    def __init__(self, mode: str, target: str | None = None) -> None:
        self.mode, self.target = mode, target
        self.rec = rr.RecordingStream(APPLICATION_ID, recording_id=str(uuid.uuid4()),
                                      send_properties=False)
        self._stack = contextlib.ExitStack()
        self.path: Path | None = None
        if mode == "spawn":
            if not can_spawn_viewer():
                raise IvosError("no rerun viewer can be started here (no display, or no "
                                "`rerun` executable): use --save FILE.rrd or --connect URL")
            self.rec.spawn()
        elif mode == "connect":
            self.rec.connect_grpc(target or "rerun+http://127.0.0.1:9876/proxy")
        elif mode == "save":
            assert target is not None
            self.path = Path(target)
            try:
                tmp = self._stack.enter_context(atomic_path(self.path))
            except OSError as exc:
                raise IvosError(f"cannot write the recording here: {exc.strerror or exc}",
                                file=self.path) from exc
            self.rec.save(str(tmp))
        else:
            raise IvosError(f"unknown viewer mode {mode!r} (spawn, connect or save)")
        self.log = LiveLog(self.rec)

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> None:
        failure: Exception | None = None
        try:
            self.rec.flush()
        except Exception as err:  # e.g. a --connect URL nobody listens on
            failure = err
        finally:
            self.rec.disconnect()
            self._stack.__exit__(exc_type, exc, tb)
        if failure is not None and exc_type is None:
            raise IvosError(f"the rerun stream failed: {failure}",
                            file=self.target or self.mode) from failure
