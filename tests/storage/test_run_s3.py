"""`ivos-bench run` against a real S3 API (moto): the dataset and the index in a bucket,
RUN_DIR on the local disk or in the bucket, in this process and in worker processes; the
predictions and scores are those of a run on the local disk. Storage options reach the
workers and never RUN_DIR; an interrupted run in the bucket resumes."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from cli_main import run_main
from digests import run_digest
from s3_server import S3Server

from ivos_bench import run_folder as rf
from ivos_bench.errors import IvosError
from ivos_bench.harness import run_segmenter

SPEC = "motion"  # as the local_run fixture runs it
PLUGINS = Path(__file__).resolve().parents[1] / "harness" / "plugin_fixtures.py"
REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def s3_world(s3: S3Server, tiny_world: tuple[Path, Path]) -> str:
    """``s3://<bucket>``: the tiny world at ``world/``, its index (built by the CLI from
    the bucket) at ``world.index``."""
    bucket = f"s3://{s3.bucket()}"
    s3.upload(tiny_world[0], f"{bucket}/world")
    subprocess.run([sys.executable, "-m", "ivos_bench", "index", f"{bucket}/world", "-o",
                    f"{bucket}/world.index"], check=True, capture_output=True, env=_env())
    return bucket


def _env(**changes: str | None) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(REPO), env.get("PYTHONPATH")) if p)
    for k, v in changes.items():
        if v is None:
            env.pop(k, None)
        else:
            env[k] = v
    return env


def _download(s3: S3Server, uri: str, dest: Path) -> Path:
    s3.filesystem().get(uri.removeprefix("s3://"), str(dest), recursive=True)
    return dest


def test_run_reads_the_index_in_s3_and_writes_a_local_run_dir(
        s3_world: str, local_run: Path, tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    index = f"{s3_world}/world.index"
    code, _out, err = run_main(["run", index, "--segmenter", SPEC, "--protocol", "hri",
                               "--save-probabilities", "-o", str(tmp_path / "run")], capsys)
    assert code == 0, err
    assert run_digest(tmp_path / "run") == run_digest(local_run)
    run = rf.read_run_json(tmp_path / "run")
    assert run["dataset"]["index_path"] == index  # the URI as given, nothing more


def test_run_dir_in_s3_has_the_bytes_of_a_local_run(
        s3: S3Server, s3_world: str, local_run: Path, tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    """In this process, credentials from the environment (worker processes: the
    --storage-option test below, in a process of its own: a forkserver started here would
    keep this test session's environment for the tests after it)."""
    out_uri = f"{s3_world}/runs/inprocess"
    code, out, err = run_main(["run", f"{s3_world}/world.index", "--segmenter", SPEC,
                               "--protocol", "hri", "--save-probabilities", "-o", out_uri],
                              capsys)
    assert code == 0, err
    assert f"wrote {out_uri}" in out
    assert rf.read_run_json(out_uri)["status"] == "complete"
    assert len(rf.read_scores(out_uri))
    assert run_digest(_download(s3, out_uri, tmp_path / "got")) == run_digest(local_run)


def test_a_missing_local_index_is_named(tmp_path: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    code, _out, err = run_main(["run", str(tmp_path / "nope"), "--segmenter", SPEC,
                               "--protocol", "hri", "-o", str(tmp_path / "run")], capsys)
    assert code != 0 and "nope" in err and "does not exist" in err
    assert "Traceback" not in err


def test_storage_options_reach_worker_processes_and_never_the_run_dir(
        s3: S3Server, s3_world: str, local_run: Path, tmp_path: Path) -> None:
    """--workers 2, RUN_DIR in the bucket. The endpoint and the credentials come only from
    --storage-option (the environment points at a closed port and holds none), so the
    forkserver workers read the frames with what the client sent them; the bytes are a
    local run's, and the secret is in no byte of RUN_DIR nor of the output."""
    secret = "s3cr3t-Zq8-never-written"
    out_uri = f"{s3_world}/runs/secret"
    env = _env(AWS_ENDPOINT_URL="http://127.0.0.1:9", AWS_ACCESS_KEY_ID=None,
               AWS_SECRET_ACCESS_KEY=None, AWS_EC2_METADATA_DISABLED="true")
    proc = subprocess.run(
        [sys.executable, "-m", "ivos_bench", "run", f"{s3_world}/world.index",
         "--segmenter", SPEC, "--protocol", "hri", "--save-probabilities", "--workers", "2",
         "-o", out_uri, "--storage-option", f"endpoint_url={s3.endpoint}",
         "--storage-option", "key=testing", "--storage-option", f"secret={secret}"],
        capture_output=True, env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr.decode()
    got = _download(s3, out_uri, tmp_path / "got")
    assert run_digest(got) == run_digest(local_run)
    assert secret.encode() not in proc.stdout + proc.stderr
    files = [p for p in got.rglob("*") if p.is_file()]
    assert files and not [p for p in files if secret.encode() in p.read_bytes()]
    run = json.loads((got / "run.json").read_text())
    assert {u["worker"] for u in run["units"]} != {None}


def test_an_interrupted_run_in_s3_resumes_to_the_bytes_of_an_uninterrupted_one(
        s3: S3Server, s3_world: str, tiny_world: tuple[Path, Path], tmp_path: Path,
        monkeypatch: pytest.MonkeyPatch) -> None:
    spec = f"{PLUGINS}:InterruptOnMug"
    index, out_uri = f"{s3_world}/world.index", f"{s3_world}/runs/resumed"
    marker = tmp_path / "interrupt"
    marker.write_text("")
    monkeypatch.setenv("IVOS_TEST_INTERRUPT", str(marker))
    with pytest.raises(KeyboardInterrupt):
        run_segmenter(index, spec, "hri", out_uri, progress=False)
    run = rf.read_run_json(out_uri)
    assert run["status"] == "interrupted"
    assert [u["status"] for u in run["units"]] == ["done", "pending"]
    with pytest.raises(IvosError, match="exists and is not empty: use --resume"):
        run_segmenter(index, spec, "hri", out_uri, progress=False)
    marker.unlink()
    done = run_segmenter(index, spec, "hri", out_uri, resume=True, progress=False)
    fresh = run_segmenter(tiny_world[1], spec, "hri", tmp_path / "fresh", progress=False)
    assert done.ok and done.run["status"] == "complete"
    assert done.run["units"][0]["timings"] == run["units"][0]["timings"]  # kept, not rerun
    assert run_digest(_download(s3, out_uri, tmp_path / "got")) == run_digest(tmp_path / "fresh")
    assert done.run["sequences"] == fresh.run["sequences"]
