"""`run --executor dask` on a cluster started with the `dask` command line (a scheduler
and a worker, each its own process) with the dataset and the index only in the bucket:
the workers read the frames from S3 with the storage options the client sent them, the
client writes RUN_DIR to the bucket, and the bytes are those of a local-disk run."""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from cli_main import run_main
from digests import run_digest
from s3_server import S3Server, free_port

from ivos_bench import run_folder as rf

distributed = pytest.importorskip("distributed")

SPEC = "motion"  # as the local_run fixture runs it
REPO = Path(__file__).resolve().parents[2]
SECRET = "dask-s3cr3t-never-written"


def _dask() -> str:
    beside = Path(sys.executable).with_name("dask")
    found = str(beside) if beside.exists() else shutil.which("dask")
    if found is None:
        pytest.skip("the dask command line is not installed")
    return found


def _wait_for_port(port: int, proc: subprocess.Popen[bytes], timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=1).close()
            return
        except OSError:
            if proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError("the dask scheduler did not start") from None
            time.sleep(0.1)


@pytest.fixture
def dask_cluster(s3: S3Server, tmp_path: Path) -> Iterator[str]:
    """The address of a scheduler and one single-threaded worker, separate processes whose
    environment has no S3 credentials and an endpoint that answers nothing."""
    dask = _dask()
    env = dict(os.environ)
    for key in ("AWS_ACCESS_KEY_ID", "AWS_SECRET_ACCESS_KEY"):
        env.pop(key, None)
    env.update(AWS_ENDPOINT_URL="http://127.0.0.1:9", AWS_EC2_METADATA_DISABLED="true",
               PYTHONPATH=os.pathsep.join(p for p in (str(REPO), env.get("PYTHONPATH"))
                                          if p))
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    log = (tmp_path / "dask.log").open("wb")
    procs: list[subprocess.Popen[bytes]] = []
    try:
        procs.append(subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port",
                                       str(port), "--no-dashboard"], env=env, cwd=tmp_path,
                                      stdout=log, stderr=subprocess.STDOUT))
        _wait_for_port(port, procs[0], 30)
        procs.append(subprocess.Popen([dask, "worker", address, "--nworkers", "1",
                                       "--nthreads", "1", "--no-dashboard",
                                       "--local-directory", str(tmp_path / "scratch")],
                                      env=env, cwd=tmp_path, stdout=log,
                                      stderr=subprocess.STDOUT))
        with distributed.Client(address, timeout="30s") as client:
            client.wait_for_workers(1, timeout=60)
        yield address
    finally:
        for proc in reversed(procs):
            proc.terminate()
            try:
                proc.wait(15)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        log.close()


def test_dask_workers_read_the_bucket_and_the_client_writes_the_run(
        s3: S3Server, tiny_world: tuple[Path, Path], local_run: Path, dask_cluster: str,
        storage_settings: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bucket = f"s3://{s3.bucket()}"
    s3.upload(tiny_world[0], f"{bucket}/world")
    options = ["--storage-option", f"endpoint_url={s3.endpoint}", "--storage-option",
               "key=testing", "--storage-option", f"secret={SECRET}"]
    code, _out, err = run_main(["index", f"{bucket}/world", "-o", f"{bucket}/world.index",
                                *options], capsys)
    assert code == 0, err
    out_uri = f"{bucket}/run"
    code, out, err = run_main(["run", f"{bucket}/world.index", "--segmenter", SPEC,
                               "--protocol", "hri", "--save-probabilities", "--executor",
                               "dask", "--address", dask_cluster, "-o", out_uri, *options],
                              capsys)
    assert code == 0, err
    run = rf.read_run_json(out_uri)
    assert run["options"]["executor"] == "dask" and run["status"] == "complete"
    assert str(os.getpid()) not in {u["worker"].rsplit(":", 1)[1] for u in run["units"]}
    got = tmp_path / "got"
    s3.filesystem().get(out_uri.removeprefix("s3://"), str(got), recursive=True)
    assert run_digest(got) == run_digest(local_run)
    assert SECRET not in out + err
    assert not [p for p in got.rglob("*") if p.is_file() and SECRET.encode() in p.read_bytes()]
