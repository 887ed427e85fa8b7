"""``export`` from an index whose dataset is in object storage (a real S3 API: moto's
server), to a local folder and to a URI: the same files, byte for byte, as the export of
the local index; a missing frame object is a one-line error naming it."""

from __future__ import annotations

from pathlib import Path

import pytest
from cli_main import run_main
from s3_server import S3Server
from storage_worlds import World, copy_to_memory, make_world, store_tree, tree, upload_world

from ivos_bench import open_index, storage
from ivos_bench.index.build import build_index
from ivos_bench.index.export import export


@pytest.fixture(scope="module")
def world(tmp_path_factory: pytest.TempPathFactory) -> World:
    return make_world(tmp_path_factory.mktemp("export-world"))


@pytest.fixture(scope="module")
def s3_world(s3: S3Server, world: World) -> str:
    return upload_world(s3, world, "export")


@pytest.mark.parametrize("to", ["davis", "coco", "youtube-vis"])
def test_export_from_s3_equals_export_from_local(
        to: str, world: World, s3_world: str, s3: S3Server, tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    code, _, _ = run_main(["export", str(world.index), "--to", to, "-o",
                           str(tmp_path / "local")], capsys)
    assert code == 0
    code, out, err = run_main(["export", f"{s3_world}/world.index", "--to", to, "-o",
                               str(tmp_path / "from-s3")], capsys)
    assert code == 0, err
    expected = tree(tmp_path / "local")
    assert len(expected) > 20
    assert tree(tmp_path / "from-s3") == expected  # same files, same bytes
    code, out, err = run_main(["export", f"{s3_world}/world.index", "--to", to, "-o",
                               f"{s3_world}/export-{to}"], capsys)
    assert code == 0, err
    assert out.startswith(f"{s3_world}/export-{to}: ")
    remote = store_tree(s3.filesystem(), f"{s3_world.removeprefix('s3://')}/export-{to}")
    assert remote == expected


def test_export_to_an_existing_uri_needs_force(world: World, s3_world: str,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    dest = f"{s3_world}/export-twice"
    assert run_main(["export", str(world.index), "--to", "coco", "-o", dest], capsys)[0] == 0
    code, _, err = run_main(["export", str(world.index), "--to", "coco", "-o", dest], capsys)
    assert code != 0
    assert err.strip() == f"error: {dest}: exists and is not empty (use --force to replace it)"
    code, _, err = run_main(["export", str(world.index), "--to", "coco", "-o", dest,
                             "--force"], capsys)
    assert code == 0, err


def test_symlink_of_store_frames_is_refused(s3_world: str, tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run_main(["export", f"{s3_world}/world.index", "--to", "davis", "-o",
                             str(tmp_path / "out"), "--symlink"], capsys)
    assert code != 0 and "Traceback" not in err
    assert err.startswith(f"error: {s3_world}/world/") and "cannot symlink" in err
    assert not (tmp_path / "out").exists()


def test_a_missing_frame_object_is_one_line_naming_it(
        world: World, s3: S3Server, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bucket = f"s3://{s3.bucket('export-missing')}"
    s3.upload(world.root, f"{bucket}/world")
    build_index(f"{bucket}/world", f"{bucket}/world.index", progress=False)
    idx = open_index(f"{bucket}/world.index")
    frames = idx.frames()
    file = str(frames[frames["annotated"]]["file"].iloc[3])
    s3.filesystem().rm_file(f"{bucket.removeprefix('s3://')}/world/{file}")
    code, out, err = run_main(["export", f"{bucket}/world.index", "--to", "davis", "-o",
                               str(tmp_path / "out")], capsys)
    assert code != 0 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    assert lines[0].startswith(f"error: {bucket}/world/{file}: no such file")
    assert not (tmp_path / "out").exists()  # the local output is all or nothing


def test_export_through_memory_store(world: World, tmp_path: Path) -> None:
    copy_to_memory(world.root, "memory://export/world")
    build_index("memory://export/world", "memory://export/world.index", progress=False)
    n = export(open_index("memory://export/world.index"), "davis", "memory://export/out")
    assert n == export(open_index(world.index), "davis", tmp_path / "local")
    out = storage.as_path("memory://export/out")
    assert isinstance(out, storage.StorePath)
    for rel, data in tree(tmp_path / "local").items():
        assert (out / rel).read_bytes() == data, rel
