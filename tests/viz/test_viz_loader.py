"""The rerun data loader (``rerun-importer-ivos-bench``, ivos_bench.cli.rerun_loader) and
``ivos-bench view --connect``, on a tiny synthetic world, its index and an oracle run.

The loader runs in a subprocess as rerun runs it (path first, rerun's options after), its
stdout saved as an .rrd and read back. The last tests run the real ``rerun`` executable:
``rerun INDEX --save`` with the loader on PATH, and ``rerun --save`` receiving ``view
--connect``."""

from __future__ import annotations

import importlib
import importlib.util
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from viz_fixtures import read_rrd

from ivos_bench import open_index
from ivos_bench.cli import rerun_loader
from ivos_bench.viz.blueprint import paths

ROOT = Path(__file__).resolve().parents[2]
RERUN_ARGS = ["--application-id", "x", "--recording-id", "rec_given"]
SCRIPT = "rerun-importer-ivos-bench"


def _env(**extra: str) -> dict[str, str]:
    """This checkout first on the path (the venv may hold another one), plus ``extra``."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env.update(extra)
    return env


def _cli(*args: str | Path, cwd: Path) -> None:
    subprocess.run([sys.executable, "-m", "ivos_bench", *map(str, args)], cwd=cwd,
                   env=_env(), check=True, capture_output=True, timeout=300)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``tmp/w`` (synth --preset tiny), ``tmp/w.index`` and ``tmp/R`` (an oracle hri run)."""
    d = tmp_path_factory.mktemp("loader")
    _cli("synth", "--preset", "tiny", "w", cwd=d)
    _cli("index", "w", "-o", "w.index", cwd=d)
    _cli("run", "w.index", "--segmenter", "oracle", "--protocol", "hri", "-o", "R", cwd=d)
    return d


def load(path: Path | str, out: Path, *extra: str, **env: str
         ) -> subprocess.CompletedProcess[bytes]:
    """Run the loader on ``path`` as rerun does, its stdout into ``out``."""
    with out.open("wb") as f:
        return subprocess.run([sys.executable, "-m", "ivos_bench.cli.rerun_loader", str(path),
                               *RERUN_ARGS, *extra], stdout=f, stderr=subprocess.PIPE,
                              env=_env(**env), timeout=300)


def _image_frames(ents: dict, sequence_id: str) -> list[int]:
    return ents[paths(sequence_id).image].frames_with("EncodedImage:blob")


def test_index_info_json_logs_every_sequence_into_rerun_recording(tiny: Path,
                                                                 tmp_path: Path) -> None:
    out = tmp_path / "w.rrd"
    # rerun's other options and one it may add some day are accepted, not applied
    proc = load(tiny / "w.index" / "meta" / "info.json", out, "--entity-path-prefix", "p",
                "--static", "--timeless", "--time_sequence", "frame=3", "--sequence", "frame=3",
                "--time_duration_nanos", "t=5", "--a-future-option", "v")
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == b""
    ents, recordings, blueprints = read_rrd(out)
    # the recording rerun proposed; the application it proposes for the index folder
    assert [(r.application_id, r.recording_id) for r in recordings] == [("w", "rec_given")]
    assert [b.application_id for b in blueprints] == ["w"]
    idx = open_index(tiny / "w.index")
    ids = idx.sequences()["sequence_id"].tolist()
    assert len(ids) == 10
    for sid in ids:
        assert _image_frames(ents, sid) == idx.frames(sequence=sid)["frame_index"].tolist()
        assert paths(sid).ground_truth in ents
    assert not any("/runs/" in e for e in ents)


def test_the_viewer_s_open_recording_wins(tiny: Path, tmp_path: Path) -> None:
    out = tmp_path / "w.rrd"
    proc = load(tiny / "w.index" / "meta" / "info.json", out, "--opened-application-id",
                "mine", "--opened-recording-id", "rec_open", IVOS_BENCH_LOADER_MAX_SEQUENCES="1")
    assert proc.returncode == 0, proc.stderr
    _, recordings, _ = read_rrd(out)
    assert [(r.application_id, r.recording_id) for r in recordings] == [("mine", "rec_open")]


def test_run_json_logs_the_run_s_sequences_with_predictions(tiny: Path, tmp_path: Path) -> None:
    out = tmp_path / "r.rrd"
    proc = load(tiny / "R" / "run.json", out)
    assert proc.returncode == 0, proc.stderr
    ents, recordings, _ = read_rrd(out)
    assert [(r.application_id, r.recording_id) for r in recordings] == [("R", "rec_given")]
    predicted = sorted({p.parent.relative_to(tiny / "R" / "predictions").as_posix()
                        for p in (tiny / "R" / "predictions").rglob("*.png")})
    assert predicted
    idx = open_index(tiny / "w.index")
    for sid in predicted:
        pred = ents[paths(sid).prediction("R")].frames_with("SegmentationImage:buffer")
        names = sorted(p.stem for p in (tiny / "R" / "predictions" / sid).glob("*.png"))
        frames = idx.frames(sequence=sid)
        assert pred == sorted(frames.loc[frames["name"].isin(names), "frame_index"].tolist())


def test_max_sequences_caps_and_names_what_is_left_out(tiny: Path, tmp_path: Path) -> None:
    out = tmp_path / "w.rrd"
    proc = load(tiny / "w.index" / "meta" / "info.json", out,
                IVOS_BENCH_LOADER_MAX_SEQUENCES="3")
    assert proc.returncode == 0
    ents = read_rrd(out)[0]
    assert len([e for e in ents if e.endswith("/image")]) == 3
    err = proc.stderr.decode()
    assert err.count("\n") == 1 and "first 3 sequences; 7 left out" in err
    assert "IVOS_BENCH_LOADER_MAX_SEQUENCES" in err
    bad = load(tiny / "w.index" / "meta" / "info.json", out, IVOS_BENCH_LOADER_MAX_SEQUENCES="x")
    assert bad.returncode == 1 and out.stat().st_size == 0
    assert "IVOS_BENCH_LOADER_MAX_SEQUENCES" in bad.stderr.decode()


@pytest.mark.parametrize("rel", [
    "w.index", "R", "w", "w.index/sequences.parquet", "R/scores.parquet", "R/predictions",
    "w/no-such-file", "no-such-folder", "",
])
def test_everything_else_is_incompatible(tiny: Path, tmp_path: Path, rel: str) -> None:
    out = tmp_path / "x.rrd"
    path = tiny / rel if rel else tmp_path  # "": an empty folder
    proc = load(path, out)
    assert proc.returncode == rerun_loader.INCOMPATIBLE_EXIT_CODE == 66
    assert out.stat().st_size == 0 and proc.stderr == b""


def test_another_tool_s_info_json_and_run_json_are_incompatible(tmp_path: Path) -> None:
    (tmp_path / "lerobot" / "meta").mkdir(parents=True)  # a LeRobot dataset has meta/info.json
    (tmp_path / "lerobot" / "meta" / "info.json").write_text('{"codebase_version": "v2.1"}')
    (tmp_path / "run.json").write_text('{"schema": "something-else"}')
    (tmp_path / "meta").mkdir()
    (tmp_path / "meta" / "info.json").write_text("not json")
    for path in ("lerobot/meta/info.json", "run.json", "meta/info.json"):
        assert rerun_loader.main([str(tmp_path / path), *RERUN_ARGS]) == 66


def test_deciding_imports_neither_rerun_nor_pandas(tiny: Path) -> None:
    targets = [str(tiny / "w.index"), str(tiny / "R" / "units")]
    code = ("import sys\nfrom ivos_bench.cli import rerun_loader as m\n"
            f"codes = [m.main([p, '--recording-id', 'r']) for p in {targets!r}]\n"
            "heavy = [n for n in ('rerun', 'pandas', 'numpy', 'pyarrow') if n in sys.modules]\n"
            "print(codes, heavy)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=_env(), timeout=60, check=True).stdout
    assert out.strip() == "[66, 66] []"


def test_a_broken_index_is_one_line_and_exit_1(tiny: Path, tmp_path: Path) -> None:
    broken = tmp_path / "broken.index"
    shutil.copytree(tiny / "w.index", broken)
    (broken / "sequences.parquet").write_bytes(b"not parquet")
    out = tmp_path / "b.rrd"
    proc = load(broken / "meta" / "info.json", out)
    assert proc.returncode == 1
    assert out.stat().st_size == 0
    err = proc.stderr.decode()
    assert err.count("\n") == 1 and err.startswith(f"{SCRIPT}: ")
    assert "sequences.parquet" in err


def test_a_run_whose_index_is_gone_is_one_line_and_exit_1(tiny: Path, tmp_path: Path) -> None:
    run = tmp_path / "moved"
    shutil.copytree(tiny / "R", run)
    info = json.loads((run / "run.json").read_text())
    info["dataset"]["index_path"] = str(tmp_path / "gone.index")
    (run / "run.json").write_text(json.dumps(info))
    out = tmp_path / "r.rrd"
    proc = load(run / "run.json", out)
    assert proc.returncode == 1 and out.stat().st_size == 0
    err = proc.stderr.decode()
    assert err.count("\n") == 1 and "gone.index" in err and "no longer there" in err


def test_parse_args_takes_every_rerun_option_and_ignores_unknown_ones() -> None:
    argv = ["p"]
    for flag, takes_value in rerun_loader.RERUN_OPTIONS.items():
        argv += [flag, "v"] if takes_value else [flag]
    args = rerun_loader.parse_args([*argv, "--unknown", "u", "--flag"])
    assert args.path == "p" and args.recording_id == ["v"] and args.static


def test_incompatible_exit_code_is_rerun_s() -> None:
    import rerun as rr

    assert rerun_loader.INCOMPATIBLE_EXIT_CODE == rr.EXTERNAL_IMPORTER_INCOMPATIBLE_EXIT_CODE


def test_console_script_is_declared_and_resolves_to_main() -> None:
    tomllib = pytest.importorskip("tomllib")  # Python 3.11+
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    target = scripts[SCRIPT]
    assert SCRIPT.startswith("rerun-importer-")  # the prefix rerun 0.41 looks for on PATH
    module, _, attr = target.partition(":")
    func = getattr(importlib.import_module(module), attr)
    assert func is rerun_loader.main and callable(func)


# ------------------------------------------------------------- the real rerun executable


def _rerun_binary() -> Path:
    """rerun's own executable (not the Python wrapper, whose child would outlive a kill)."""
    spec = importlib.util.find_spec("rerun_cli")
    exe = Path(spec.origin).parent / "rerun" if spec and spec.origin else None
    if exe is None or not exe.is_file():
        pytest.skip("no rerun executable")
    return exe


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _wait_listening(port: int, proc: subprocess.Popen[bytes], timeout: float = 30) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        assert proc.poll() is None, "rerun exited early"
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.5):
                return
        except OSError:
            time.sleep(0.1)
    raise AssertionError(f"rerun did not listen on {port}")


def _stop(proc: subprocess.Popen[bytes], timeout: float = 15) -> None:
    """Ctrl-C (rerun writes its --save file out), then terminate if it lingers."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.terminate()
            proc.wait(10)


@pytest.mark.slow
def test_rerun_opens_an_index_folder_through_the_loader(tiny: Path, tmp_path: Path) -> None:
    bindir = tmp_path / "bin"
    bindir.mkdir()
    script = bindir / SCRIPT
    script.write_text(f'#!/bin/sh\nexec "{sys.executable}" -m ivos_bench.cli.rerun_loader "$@"\n')
    script.chmod(0o755)
    out = tmp_path / "opened.rrd"
    env = _env(PATH=f"{bindir}{os.pathsep}{os.environ.get('PATH', '')}")
    proc = subprocess.Popen([str(_rerun_binary()), str(tiny / "w.index"), "--save", str(out),
                             "--port", str(_free_port())], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        _, err = proc.communicate(timeout=120)
    finally:
        _stop(proc)
    assert proc.returncode == 0, err.decode()[-2000:]
    ents, recordings, blueprints = read_rrd(out)
    assert [r.application_id for r in recordings] == ["w"]
    assert [b.application_id for b in blueprints] == ["w"]
    idx = open_index(tiny / "w.index")
    for sid in idx.sequences()["sequence_id"]:  # each frame once: the folder is logged once
        assert _image_frames(ents, sid) == idx.frames(sequence=sid)["frame_index"].tolist()


def test_view_connect_without_a_viewer_is_one_clear_error(tiny: Path) -> None:
    url = f"rerun+http://127.0.0.1:{_free_port()}/proxy"
    start = time.monotonic()
    proc = subprocess.run([sys.executable, "-m", "ivos_bench", "view", str(tiny / "w.index"),
                           "--connect", url], capture_output=True, text=True, env=_env(),
                          timeout=120)
    assert proc.returncode == 1 and proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and f"no rerun viewer listens at {url}" in proc.stderr
    assert time.monotonic() - start < 30


def test_view_connect_is_exclusive_of_the_other_outputs(tiny: Path) -> None:
    proc = subprocess.run([sys.executable, "-m", "ivos_bench", "view", str(tiny / "w.index"),
                           "--connect", "rerun+http://127.0.0.1:1/proxy", "--spawn"],
                          capture_output=True, text=True, env=_env(), timeout=120)
    assert proc.returncode == 2 and "at most one of" in proc.stderr


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore:RRD file has no footer")  # rerun --save stopped by a signal
def test_view_connect_streams_into_a_running_viewer(tiny: Path, tmp_path: Path) -> None:
    port, out = _free_port(), tmp_path / "received.rrd"
    server = subprocess.Popen([str(_rerun_binary()), "--port", str(port), "--save", str(out)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        _wait_listening(port, server)
        url = f"rerun+http://127.0.0.1:{port}/proxy"
        sid = "tasks/pouring/human/s01"
        proc = subprocess.run([sys.executable, "-m", "ivos_bench", "view", str(tiny / "w.index"),
                               "--sequence", sid, "--connect", url], capture_output=True,
                              text=True, env=_env(), timeout=300)
        assert proc.returncode == 0, proc.stderr
        assert f"sent to the rerun viewer at {url}" in proc.stderr
    finally:
        _stop(server)
    ents, recordings, blueprints = read_rrd(out)
    assert [r.application_id for r in recordings] == ["ivos-bench"] and blueprints
    frames = open_index(tiny / "w.index").frames(sequence=sid)
    assert _image_frames(ents, sid) == frames["frame_index"].tolist()
