"""``ivos-bench live``: teach a segmenter on a camera or video stream and segment what
follows, shown in rerun and recorded into the IVOS raw layout (docs/live.md)."""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import click

from ivos_bench.vocab import ILLUMINATIONS, TRANSFORMATIONS


@contextlib.contextmanager
def _sigint_sets(stop: threading.Event) -> Iterator[None]:
    """While the block runs, the first Ctrl-C (SIGINT) sets ``stop``; a second one
    interrupts at once (KeyboardInterrupt). Only the main thread can install it."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(_sig: int, _frame: Any) -> None:
        stop.set()
        signal.signal(signal.SIGINT, signal.default_int_handler)

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def hri_teach_frames() -> int:
    """The number of teaching frames of the ``hri`` protocol (its rules file)."""
    from ivos_bench.index.protocols import load_protocols

    return int(load_protocols()["hri"]["teach"].get("num_frames", 2))


@click.command("live")
@click.option("--segmenter", "spec", required=True, metavar="SPEC",
              help="Entry-point name (see `ivos-bench segmenters`), module:Class, or "
                   "path/to/file.py:Class.")
@click.option("--source", "src", required=True, metavar="SRC",
              help="A video file, a folder of frames (natural name order) or a camera index.")
@click.option("--teach-seconds", type=float, default=None, metavar="S",
              help="Teach on the frames of the first S seconds of the stream.")
@click.option("--teach-frames", type=click.IntRange(min=1), default=None, metavar="N",
              help="Teach on the first N frames [default: the hri protocol's count, 2].")
@click.option("--instance", default="object1", show_default=True,
              help="The taught object (an instance name: category and digits).")
@click.option("--category", default=None, help="Its category [default: the instance without "
              "its digits].")
@click.option("--transformation", type=click.Choice(TRANSFORMATIONS), default="translation",
              show_default=True, help="How the object is moved (the recording's folder).")
@click.option("--illumination", type=click.Choice(ILLUMINATIONS), default="indoor",
              show_default=True, help="The lighting (the recording's folder).")
@click.option("--spawn", "viewer", flag_value="spawn", help="Show it in a new rerun viewer.")
@click.option("--connect", metavar="URL", default=None,
              help="Stream to a running rerun viewer (rerun+http://host:9876/proxy).")
@click.option("--save", "save", type=click.Path(dir_okay=False, path_type=Path), default=None,
              metavar="OUT.rrd", help="Write the stream to an .rrd file.")
@click.option("--record", type=click.Path(file_okay=False, path_type=Path), default=None,
              metavar="DIR", help="Record the session into the IVOS raw dataset DIR.")
@click.option("--param", "params", multiple=True, metavar="KEY=VALUE",
              help="Segmenter parameter (repeatable; `ivos-bench segmenters --verbose`).")
@click.option("--max-frames", type=click.IntRange(min=1), default=None,
              help="Stop after reading this many frames.")
@click.option("--duration", type=float, default=None, metavar="S",
              help="Stop after S seconds of stream.")
@click.option("--no-pace", is_flag=True, help="Read a file or folder as fast as it is "
              "consumed instead of at its frame rate: nothing is dropped and every frame "
              "after the teaching ones is segmented (adaptation is waited for).")
@click.option("--fps", type=float, default=None,
              help="Frame rate of the source [default: the file's; folders 30].")
@click.option("--queue", "queue_size", type=click.IntRange(min=1), default=2, show_default=True,
              help="Frames the capture queue holds; older ones are dropped when full.")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed given to teach.")
@click.option("--force", is_flag=True, help="Replace an existing recorded session.")
def live(spec: str, src: str, teach_seconds: float | None, teach_frames: int | None,
         instance: str, category: str | None, transformation: str, illumination: str,
         viewer: str | None, connect: str | None, save: Path | None, record: Path | None,
         params: tuple[str, ...], max_frames: int | None, duration: float | None,
         no_pace: bool, fps: float | None, queue_size: int, seed: int, force: bool) -> None:
    """Teach segmenter SPEC on the first frames of SRC (the hri `teach`: frames, no
    masks), adapting in the background while frames are shown, then segment each frame
    as it arrives. Ctrl-C stops cleanly (exit 0): the recording and the .rrd are closed.
    A summary (frames read, shown, dropped; latency; adaptation time) ends on stderr."""
    from ivos_bench.annotations.schema import category_of
    from ivos_bench.errors import IvosError
    from ivos_bench.harness.discovery import resolve
    from ivos_bench.harness.params import build_config, parse_param_args
    from ivos_bench.live.loop import LiveSession, TeachPlan, live_params
    from ivos_bench.live.source import Capture, open_source

    modes = [m for m, on in (("spawn", viewer), ("connect", connect), ("save", save)) if on]
    if len(modes) > 1:
        raise IvosError("give at most one of --spawn, --connect and --save")
    if teach_seconds is not None and teach_frames is not None:
        raise IvosError("give --teach-seconds or --teach-frames, not both")
    if teach_seconds is not None:
        plan = TeachPlan(seconds=teach_seconds)
    else:
        plan = TeachPlan(frames=hri_teach_frames() if teach_frames is None else teach_frames)
    if duration is not None and not duration > 0:
        raise IvosError(f"--duration must be positive, got {duration}")
    if fps is not None and not fps > 0:
        raise IvosError(f"--fps must be positive, got {fps}")

    resolved = resolve(spec)
    cls = resolved.cls
    name = cls.name or spec
    if "hri" not in cls.protocols:
        raise IvosError(f"segmenter {name} does not support the hri protocol (it supports "
                        f"{', '.join(cls.protocols)})")
    given = parse_param_args(params)
    config = build_config(cls.Config, live_params(cls, given), name)
    defaults = {k: v for k, v in cls.live_params.items() if k not in given}
    source = open_source(src, fps)
    stack = contextlib.ExitStack()
    with stack:
        stack.callback(source.close)
        try:
            seg = cls(config)
        except IvosError:
            raise
        except Exception as exc:
            raise IvosError(f"segmenter {name}: cannot be built: {type(exc).__name__}: "
                            f"{exc}") from exc
        stream = None
        if modes:
            from ivos_bench.live.rerun_log import LiveStream

            stream = stack.enter_context(LiveStream(modes[0], connect or
                                                    (str(save) if save else None)))
        recorder = None
        if record is not None:
            from ivos_bench.live.record import SessionRecorder

            w, h = source.size
            recorder = SessionRecorder(record, instance=instance, category=category,
                                       transformation=transformation,
                                       illumination=illumination, fps=source.fps, width=w,
                                       height=h, force=force)
        capture = Capture(source, queue_size, pace=not no_pace, max_frames=max_frames,
                          duration_s=duration)
        session = LiveSession(seg, capture, plan, sequence_id=f"live/{instance}", name=name,
                              instance=instance, category=category or category_of(instance),
                              seed=seed, wait_for_teach=no_pace,
                              viewer=stream.log if stream else None, recorder=recorder)
        click.echo(f"live: {name} on {source.name} ({source.size[0]}x{source.size[1]}, "
                   f"{source.fps:g} frames/s); Ctrl-C stops", err=True)
        if defaults:
            click.echo("live defaults of " + name + ": " + ", ".join(
                f"{k}={v}" for k, v in defaults.items()) + " (--param overrides)", err=True)
        try:
            with _sigint_sets(session.stop):
                stats = session.run()
        except BaseException:
            if recorder is not None:
                with contextlib.suppress(Exception):
                    recorder.close(interrupted=True)
            raise
        if recorder is not None:
            session_dir = recorder.close(interrupted=stats.stopped)
    click.echo(stats.summary(), err=True)
    if stream is not None and stream.path is not None:
        click.echo(f"wrote {stream.path}", err=True)
    if recorder is not None:
        click.echo(f"recorded {session_dir}", err=True)
    if stats.stopped:
        click.echo("stopped (Ctrl-C)", err=True)
