"""``ivos-bench live`` end to end on a written test clip: what is shown, segmented,
logged to rerun, recorded and dropped; errors; Ctrl-C."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from clip import Clip, make_clip

from tests.cli_main import run_main

ROOT = Path(__file__).resolve().parents[2]
PLUGINS = str(Path(__file__).resolve().parent / "live_plugins.py")


@pytest.fixture(scope="module")
def clip(tmp_path_factory: pytest.TempPathFactory) -> Clip:
    return make_clip(tmp_path_factory.mktemp("clip") / "clip.avi")


def _rows(rrd: Path) -> dict[str, list[int | None]]:
    """Entity -> the ``frame`` of each non-static row logged there (Clear rows excluded)."""
    from rerun.chunk import RrdReader

    out: dict[str, list[int | None]] = {}
    for chunk in RrdReader(rrd).stream().to_chunks():
        if chunk.is_static:
            continue
        rb = chunk.to_record_batch()
        names = rb.schema.names
        if any(n.startswith("Clear:") for n in names):
            continue
        frames = rb.column("frame").to_pylist() if "frame" in names else [None] * rb.num_rows
        out.setdefault(chunk.entity_path, []).extend(frames)
    return out


def _summary(err: str) -> dict[str, int]:
    """The counts of the summary line ``frames: read R, shown S (teaching T, while
    adapting A, segmented G), dropped D (queue peak Q)``."""
    import re

    m = re.search(r"read (\d+), shown (\d+) \(teaching (\d+), while adapting (\d+), segmented "
                  r"(\d+)\), dropped (\d+) \(queue peak (\d+)\)", err)
    assert m, err
    keys = ("read", "shown", "teaching", "adapting", "segmented", "dropped", "peak")
    return dict(zip(keys, map(int, m.groups()), strict=True))


def test_live_logs_every_shown_frame_and_records_an_indexable_session(
        clip: Clip, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rrd, root = tmp_path / "live.rrd", tmp_path / "ds"
    code, _, err = run_main(["live", "--segmenter", f"{PLUGINS}:Bright", "--source",
                             str(clip.path), "--teach-frames", "6", "--no-pace", "--save",
                             str(rrd), "--record", str(root), "--instance", "toy3"], capsys)
    assert code == 0, err
    n = _summary(err)
    assert n["read"] == len(clip.frames) == n["shown"] and n["dropped"] == 0  # unpaced: no drop
    assert n["teaching"] == 6 and n["segmented"] == n["shown"] - 6 - n["adapting"]
    rows = _rows(rrd)
    assert len(rows["/live/image"]) == n["shown"]
    assert len(rows["/live/prediction"]) == len(rows["/live/probability"]) == n["segmented"]
    assert rows["/live/pseudo_labels"] == list(range(6))  # the teaching frames
    assert len(rows["/live/stats/latency_ms"]) == n["segmented"]
    assert len(rows["/live/stats/dropped"]) == n["shown"]
    assert sorted(rows["/live/prediction"]) == list(range(len(clip.frames)))[-n["segmented"]:]

    session = root / "teaching" / "toy" / "toy3" / "translation" / "indoor"
    assert len(list((session / "frames").iterdir())) == n["shown"]
    meta = json.loads((session / "session.json").read_text())
    assert meta.get("interrupted") in (None, False)
    code, _, err = run_main(["index", str(root), "-o", str(tmp_path / "ds.index")], capsys)
    assert code == 0, err
    from ivos_bench import open_index

    idx = open_index(tmp_path / "ds.index")
    frames = idx.frames()
    assert len(frames) == n["shown"]
    assert int(frames["annotated"].sum()) == n["segmented"]


def test_pseudo_labels_are_not_logged_when_the_segmenter_makes_none(
        clip: Clip, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rrd = tmp_path / "live.rrd"
    code, _, err = run_main(["live", "--segmenter", f"{PLUGINS}:NoLabels", "--source",
                             str(clip.path), "--teach-frames", "3", "--no-pace",
                             "--max-frames", "20", "--save", str(rrd)], capsys)
    assert code == 0, err
    n = _summary(err)
    rows = _rows(rrd)
    assert n["read"] == 20 and len(rows["/live/image"]) == 20
    assert "/live/pseudo_labels" not in rows


def test_without_teach_options_the_hri_protocols_count_teaches(
        clip: Clip, capsys: pytest.CaptureFixture[str]) -> None:
    """No --teach-frames / --teach-seconds: the first frames the hri protocol teaches on
    (its rules file says 2), not a span of stream time that grows with the frame rate."""
    from ivos_bench.index.protocols import load_protocols

    want = int(load_protocols()["hri"]["teach"]["num_frames"])
    code, _, err = run_main(["live", "--segmenter", f"{PLUGINS}:Bright", "--source",
                             str(clip.path), "--no-pace", "--max-frames", "12"], capsys)
    assert code == 0, err
    assert want == 2 and _summary(err)["teaching"] == want


def test_teach_gets_the_first_seconds_as_the_hri_protocol_does(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A folder source in natural name order: --teach-seconds 0.5 at --fps 10 teaches on
    frames 0-4, and TeachInfo says so."""
    from ivos_bench.harness.discovery import resolve
    from ivos_bench.live.loop import LiveSession, TeachPlan
    from ivos_bench.live.source import Capture, open_source

    folder = make_clip(tmp_path / "frames", num_frames=12)
    seg = resolve(f"{PLUGINS}:Bright").cls()
    source = open_source(str(folder.path), fps=10)
    stats = LiveSession(seg, Capture(source, 2, pace=False), TeachPlan(seconds=0.5),
                        sequence_id="live/toy1", instance="toy1", category="toy", seed=7).run()
    assert stats.teaching == 5 and stats.read == 12
    info = seg.info  # type: ignore[attr-defined]
    assert info.protocol == "hri" and info.frame_indices == (0, 1, 2, 3, 4)
    assert (info.instance, info.category, info.seed, info.dataset, info.fps) == (
        "toy1", "toy", 7, "live", 10.0)
    assert seg.masks is None  # type: ignore[attr-defined]
    # natural order: frame_2 before frame_10 (PNG: exact)
    assert all(np.array_equal(a, b) for a, b in zip(seg.taught, folder.frames[:5],  # type: ignore[attr-defined]
                                                     strict=True))


def test_a_slow_segmenter_drops_frames_within_the_queue_bound(
        clip: Clip, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Paced at 60 frames/s, a segmenter that takes 50 ms a frame falls behind: frames are
    dropped (the oldest queued ones), the queue never holds more than --queue, and every
    read frame is either shown or dropped."""
    rrd = tmp_path / "live.rrd"
    code, _, err = run_main(["live", "--segmenter", f"{PLUGINS}:Bright", "--source",
                             str(clip.path), "--fps", "60", "--teach-frames", "2",
                             "--queue", "3", "--param", "delay=0.05", "--save", str(rrd)],
                            capsys)
    assert code == 0, err
    n = _summary(err)
    assert n["dropped"] > 0 and n["peak"] <= 3
    assert n["dropped"] + n["shown"] == n["read"] == len(clip.frames)
    rows = _rows(rrd)
    assert len(rows["/live/image"]) == n["shown"]
    shown = rows["/live/image"]
    assert shown == sorted(shown) and len(set(shown)) == len(shown)  # in order, each once
    dropped = rows["/live/stats/dropped"]
    assert dropped[-1] is not None


def test_bad_sources_and_plugins_are_one_line_errors(
        clip: Clip, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    empty = tmp_path / "empty"
    empty.mkdir()
    junk = tmp_path / "junk.avi"
    junk.write_bytes(b"not a video")
    cases = [([str(tmp_path / "missing.avi")], "missing.avi"),
             ([str(empty)], "no image files"),
             ([str(junk)], "junk.avi"),
             (["97"], "cannot open camera 97")]
    for src, needle in cases:
        code, _, err = run_main(["live", "--segmenter", f"{PLUGINS}:Bright", "--source", *src],
                                capsys)
        assert code == 1 and needle in err and "Traceback" not in err, err
        assert err.strip().count("\n") == 0, err
    code, _, err = run_main(["live", "--segmenter", f"{PLUGINS}:WrongShape", "--source",
                             str(clip.path), "--teach-frames", "2", "--no-pace",
                             "--record", str(tmp_path / "ds")], capsys)
    assert code == 1 and "output has shape (320, 240), expected (240, 320)" in err, err
    session = tmp_path / "ds" / "teaching" / "object" / "object1" / "translation" / "indoor"
    assert json.loads((session / "session.json").read_text())["interrupted"] is True
    code, _, err = run_main(["live", "--segmenter", f"{PLUGINS}:TeachFails", "--source",
                             str(clip.path), "--teach-frames", "2", "--no-pace"], capsys)
    assert code == 1 and "teach failed: RuntimeError: no object seen" in err, err
    code, _, err = run_main(["live", "--segmenter", f"{PLUGINS}:Bright", "--source",
                             str(clip.path), "--param", "nope=1"], capsys)
    assert code == 1 and "nope" in err, err


def test_ctrl_c_stops_cleanly_with_a_complete_recording(clip: Clip, tmp_path: Path) -> None:
    """SIGINT to a live run on a long paced source: exit 0, a line saying it was stopped,
    the .rrd readable and the recorded session closed and indexable."""
    frames = make_clip(tmp_path / "long", num_frames=600, width=160, height=120)
    rrd, root = tmp_path / "live.rrd", tmp_path / "ds"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "ivos_bench", "live", "--segmenter", f"{PLUGINS}:Bright",
         "--source", str(frames.path), "--fps", "20", "--teach-frames", "3", "--save",
         str(rrd), "--record", str(root)], cwd=ROOT, env=env, stderr=subprocess.PIPE,
        text=True)
    assert proc.stderr is not None
    line = proc.stderr.readline()  # printed once the session starts
    assert line.startswith("live: "), line
    time.sleep(2.0)
    proc.send_signal(signal.SIGINT)
    err = proc.stderr.read()
    assert proc.wait(timeout=30) == 0, err
    assert "stopped (Ctrl-C)" in err and "Traceback" not in err
    n = _summary(err)
    assert 3 < n["shown"] < 600
    assert len(_rows(rrd)["/live/image"]) == n["shown"]
    session = root / "teaching" / "object" / "object1" / "translation" / "indoor"
    assert json.loads((session / "session.json").read_text())["interrupted"] is True
    assert len(list((session / "frames").iterdir())) == n["shown"]
    out = subprocess.run([sys.executable, "-m", "ivos_bench", "index", str(root), "-o",
                          str(tmp_path / "ds.index")], cwd=ROOT, env=env, capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0, out.stderr


def test_frames_keep_being_shown_while_the_segmenter_adapts(
        clip: Clip, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Paced, a teach that takes 1 s runs in the background: the frames of that second are
    logged (the teaching stream) but not segmented; segmentation starts after it."""
    rrd = tmp_path / "live.rrd"
    code, _, err = run_main(["live", "--segmenter", f"{PLUGINS}:Bright", "--source",
                             str(clip.path), "--fps", "30", "--teach-seconds", "0.2",
                             "--param", "teach_delay=1.0", "--save", str(rrd)], capsys)
    assert code == 0, err
    n = _summary(err)
    assert n["teaching"] == 6 and n["adapting"] >= 15  # ~30 frames in that second
    assert n["segmented"] > 0 and n["shown"] == n["teaching"] + n["adapting"] + n["segmented"]
    rows = _rows(rrd)
    assert len(rows["/live/image"]) == n["shown"]
    first_segmented = min(f for f in rows["/live/prediction"] if f is not None)
    shown = sorted(f for f in rows["/live/image"] if f is not None)
    assert shown.index(first_segmented) == n["teaching"] + n["adapting"]
    import re

    m = re.search(r"adaptation: ([0-9.]+) s on 6 frames \(6 pseudo-labels\)", err)
    assert m and float(m.group(1)) >= 1.0, err


def test_viewer_options_are_checked(clip: Clip, capsys: pytest.CaptureFixture[str],
                                    monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    code, _, err = run_main(["live", "--segmenter", f"{PLUGINS}:Bright", "--source",
                             str(clip.path), "--spawn"], capsys)
    assert code == 1 and "no rerun viewer can be started here" in err, err
    code, _, err = run_main(["live", "--segmenter", f"{PLUGINS}:Bright", "--source",
                             str(clip.path), "--spawn", "--save", "x.rrd"], capsys)
    assert code == 1 and "at most one of --spawn, --connect and --save" in err, err
    code, _, err = run_main(["live", "--segmenter", f"{PLUGINS}:Bright", "--source",
                             str(clip.path), "--teach-frames", "2", "--teach-seconds", "1"],
                            capsys)
    assert code == 1 and "not both" in err, err


def test_a_segmenters_live_params_apply_unless_the_user_sets_them(
        clip: Clip, capsys: pytest.CaptureFixture[str]) -> None:
    import re

    def adaptation(err: str) -> float:
        m = re.search(r"adaptation: ([\d.]+) s", err)
        assert m, err
        return float(m.group(1))

    args = ["live", "--segmenter", f"{PLUGINS}:LiveTuned", "--source", str(clip.path),
            "--no-pace", "--max-frames", "8"]
    code, _, err = run_main(args, capsys)
    assert code == 0, err
    assert "live defaults of bright: teach_delay=0.5 (--param overrides)" in err
    assert adaptation(err) >= 0.5
    code, _, err = run_main([*args, "--param", "teach_delay=0"], capsys)
    assert code == 0, err
    assert "live defaults" not in err and adaptation(err) < 0.4


def test_motadapt_adapts_live_on_smaller_frames_and_offline_at_full_size() -> None:
    from baselines.motadapt.segmenters import MotAdaptContinuous, MotAdaptDiscrete
    from ivos_bench.harness.params import build_config
    from ivos_bench.live.loop import live_params

    for cls in (MotAdaptDiscrete, MotAdaptContinuous):
        assert build_config(cls.Config, live_params(cls, {}), cls.name).adapt_scale == 0.75
        assert build_config(cls.Config, live_params(cls, {"adapt_scale": "1"}),
                            cls.name).adapt_scale == 1.0
        assert cls.Config().adapt_scale == 1.0  # run, evaluate, the demo: full size
