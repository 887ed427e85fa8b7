"""``submit`` of a RUN_DIR in object storage (a real S3 API: moto's server): the same
zip, byte for byte, as from the local run folder; a missing run named in one line."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from cli_main import run_main
from s3_server import S3Server
from storage_worlds import World, make_world

from ivos_bench import storage


@pytest.fixture(scope="module")
def world(tmp_path_factory: pytest.TempPathFactory) -> World:
    return make_world(tmp_path_factory.mktemp("submit-world"), run=True)


@pytest.fixture(autouse=True)
def _storage_reset() -> Iterator[None]:
    yield
    storage.configure({})


def test_submit_a_run_in_s3_gives_the_local_zip(
        world: World, s3: S3Server, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert world.run is not None
    bucket = f"s3://{s3.bucket('submit')}"
    s3.upload(world.run, f"{bucket}/run")
    s3.upload(world.index, f"{bucket}/world.index")
    code, _, err = run_main(["submit", str(world.run), "-o", str(tmp_path / "local.zip")],
                            capsys)
    assert code == 0, err
    code, out, err = run_main(["submit", f"{bucket}/run", "--index", f"{bucket}/world.index",
                               "-o", str(tmp_path / "s3.zip")], capsys)
    assert code == 0, err
    assert out.startswith(f"wrote {tmp_path / 's3.zip'}: ")
    assert (tmp_path / "s3.zip").read_bytes() == (tmp_path / "local.zip").read_bytes()


def test_submit_a_missing_run_uri(s3: S3Server, tmp_path: Path,
                                  capsys: pytest.CaptureFixture[str]) -> None:
    bucket = f"s3://{s3.bucket('submit-missing')}"
    code, _, err = run_main(["submit", f"{bucket}/run", "-o", str(tmp_path / "x.zip")], capsys)
    assert code != 0 and "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {bucket}/run: ")
    assert not (tmp_path / "x.zip").exists()


def test_evaluate_a_submission_zip_in_s3(
        world: World, s3: S3Server, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert world.run is not None
    zip_path = tmp_path / "sub.zip"
    assert run_main(["submit", str(world.run), "-o", str(zip_path)], capsys)[0] == 0
    bucket = s3.bucket("submit-eval")
    s3.filesystem().pipe_file(f"{bucket}/sub.zip", zip_path.read_bytes())
    code, local, _ = run_main(["evaluate", str(world.index), "--submission", str(zip_path),
                               "--protocol", "hri"], capsys)
    assert code == 0
    code, remote, err = run_main(["evaluate", str(world.index), "--submission",
                                  f"s3://{bucket}/sub.zip", "--protocol", "hri"], capsys)
    assert code == 0, err
    assert remote == local
    code, _, err = run_main(["evaluate", str(world.index), "--submission",
                             f"s3://{bucket}/nope.zip", "--protocol", "hri"], capsys)
    assert code != 0 and err.strip() == f"error: s3://{bucket}/nope.zip: no such file"
