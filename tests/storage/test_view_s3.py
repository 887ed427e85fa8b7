"""``view --save`` with the index, its dataset and a ``--run`` folder in object storage (a
real S3 API: moto's server): the recording logs the same entities, frames and values
as the one made from the local folders."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from cli_main import run_main
from s3_server import S3Server
from storage_worlds import World, make_world, upload_world

pytest.importorskip("rerun")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "viz"))  # its .rrd reader

from viz_fixtures import read_rrd

SELECT = ["--instance", "bottle1"]


@pytest.fixture(scope="module")
def world(tmp_path_factory: pytest.TempPathFactory) -> World:
    return make_world(tmp_path_factory.mktemp("view-world"), run=True)


@pytest.fixture(scope="module")
def s3_world(s3: S3Server, world: World) -> str:
    assert world.run is not None
    return upload_world(s3, world, "view", run=world.run)


def _rows(path: Path) -> dict[str, dict[str, object]]:
    return {k: vars(v) for k, v in read_rrd(path)[0].items()}


def test_view_from_s3_logs_what_the_local_view_logs(
        world: World, s3_world: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert world.run is not None
    code, _, err = run_main(["view", str(world.index), "--run", str(world.run), *SELECT,
                             "--save", str(tmp_path / "local.rrd")], capsys)
    assert code == 0, err
    code, out, err = run_main(["view", f"{s3_world}/world.index", "--run", f"{s3_world}/run",
                               *SELECT, "--save", str(tmp_path / "s3.rrd")], capsys)
    assert code == 0, err
    assert out.startswith(f"wrote {tmp_path / 's3.rrd'}")
    local, remote = _rows(tmp_path / "local.rrd"), _rows(tmp_path / "s3.rrd")
    assert sorted(remote) == sorted(local)
    kinds = " ".join(local)
    for part in ("image", "ground_truth", "prediction", "probabilit", "pseudo"):
        assert part in kinds, part  # the run's layers are there to compare
    for entity, rows in local.items():
        assert remote[entity] == rows, entity


def test_run_sequences_name_the_run_by_its_last_uri_part(
        world: World, s3_world: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr("ivos_bench.viz.recording.can_spawn_viewer", lambda: False)
    code, _, err = run_main(["view", f"{s3_world}/world.index", "--run", f"{s3_world}/run",
                             "--run-sequences", *SELECT], capsys)
    assert code == 0, err
    written = sorted(tmp_path.glob("*.rrd"))
    assert len(written) == 1 and "run" in written[0].name


def test_a_missing_run_is_one_line_naming_the_uri(
        s3_world: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run_main(["view", f"{s3_world}/world.index", "--run",
                             f"{s3_world}/no-run", "--save", str(tmp_path / "x.rrd")], capsys)
    assert code != 0 and "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {s3_world}/no-run")
    assert not (tmp_path / "x.rrd").exists()
