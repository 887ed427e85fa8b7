"""Atomic outputs: a failed write leaves what was there before."""

from __future__ import annotations

from pathlib import Path

import pytest

from ivos_bench.atomic import (
    AtomicWriter,
    atomic_dir,
    atomic_open,
    atomic_path,
    write_bytes,
    write_text,
)
from ivos_bench.errors import IvosError


def test_write_replaces_whole_file_and_leaves_no_temp(tmp_path: Path) -> None:
    target = tmp_path / "sub" / "out.txt"
    write_text(target, "first")
    write_bytes(target, b"second")
    assert target.read_bytes() == b"second"
    assert [p.name for p in target.parent.iterdir()] == ["out.txt"]


def test_failed_dir_build_leaves_previous_folder_intact(tmp_path: Path) -> None:
    dest = tmp_path / "dataset"
    with atomic_dir(dest) as tmp:
        (tmp / "a.txt").write_text("old")
    with pytest.raises(RuntimeError), atomic_dir(dest, force=True) as tmp:
        (tmp / "b.txt").write_text("new")
        raise RuntimeError("interrupted")
    assert sorted(p.name for p in dest.iterdir()) == ["a.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dataset"]


def test_non_empty_destination_needs_force(tmp_path: Path) -> None:
    dest = tmp_path / "out"
    dest.mkdir()
    (dest / "keep.txt").write_text("x")
    with pytest.raises(IvosError, match="not empty"), atomic_dir(dest):
        pass
    with atomic_dir(dest, force=True) as tmp:
        (tmp / "new.txt").write_text("y")
    assert sorted(p.name for p in dest.iterdir()) == ["new.txt"]


def test_empty_destination_is_accepted(tmp_path: Path) -> None:
    dest = tmp_path / "empty"
    dest.mkdir()
    with atomic_dir(dest) as tmp:
        (tmp / "f").write_text("z")
    assert (dest / "f").read_text() == "z"


def test_written_file_has_the_usual_mode(tmp_path: Path) -> None:

    from ivos_bench import atomic

    write_bytes(tmp_path / "f.bin", b"x")
    with open(tmp_path / "plain.bin", "wb"):
        pass
    expected = (tmp_path / "plain.bin").stat().st_mode & 0o777
    assert (tmp_path / "f.bin").stat().st_mode & 0o777 == expected == atomic._FILE_MODE


def _listing(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


def test_interrupted_writes_leave_the_old_file_and_no_temp(tmp_path: Path,
                                                           monkeypatch: pytest.MonkeyPatch) -> None:
    from ivos_bench import atomic

    write_text(tmp_path / "a.txt", "old")
    writer = AtomicWriter(tmp_path)
    writer.write("sub/b.bin", b"old")

    def interrupted(src: object, dst: object) -> None:
        raise KeyboardInterrupt  # e.g. Ctrl-C just before the rename

    monkeypatch.setattr(atomic.os, "replace", interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_bytes(tmp_path / "a.txt", b"new")
    with pytest.raises(KeyboardInterrupt):
        writer.write("sub/b.bin", b"new")
    with pytest.raises(KeyboardInterrupt), atomic_open(tmp_path / "a.txt") as fh:
        fh.write(b"new")
    monkeypatch.undo()
    assert (tmp_path / "a.txt").read_text() == "old"
    assert (tmp_path / "sub" / "b.bin").read_bytes() == b"old"
    assert _listing(tmp_path) == ["a.txt", "sub", "sub/b.bin"]


def test_atomic_open_streams_and_a_failing_block_changes_nothing(tmp_path: Path) -> None:
    target = tmp_path / "deep" / "out.zip"
    with atomic_open(target) as fh:
        fh.write(b"part one, ")
        assert not target.exists()  # nothing visible before the block ends
        fh.write(b"part two")
    assert target.read_bytes() == b"part one, part two"
    with pytest.raises(ValueError), atomic_open(target) as fh:
        fh.write(b"half")
        raise ValueError("the producer failed")
    assert target.read_bytes() == b"part one, part two"
    assert _listing(tmp_path) == ["deep", "deep/out.zip"]


def test_atomic_open_modes(tmp_path: Path) -> None:
    from ivos_bench import atomic

    with atomic_open(tmp_path / "shared") as fh:
        fh.write(b"x")
    with atomic_open(tmp_path / "private", mode=None) as fh:
        fh.write(b"x")
    assert (tmp_path / "shared").stat().st_mode & 0o777 == atomic._FILE_MODE
    assert (tmp_path / "private").stat().st_mode & 0o777 == 0o600


def test_atomic_writer_makes_folders_replaces_files_and_cleans_up(tmp_path: Path) -> None:
    writer = AtomicWriter(tmp_path / "run")
    assert writer.write("predictions/a/b/00000.png", b"one") == (
        tmp_path / "run" / "predictions" / "a" / "b" / "00000.png")
    writer.write("predictions/a/b/00001.png", b"two")
    writer.write(Path("predictions/a/b/00000.png"), b"three")
    run = tmp_path / "run"
    assert (run / "predictions/a/b/00000.png").read_bytes() == b"three"
    assert (run / "predictions/a/b/00001.png").read_bytes() == b"two"
    with pytest.raises(TypeError):
        writer.write("predictions/a/b/00001.png", "not bytes")  # type: ignore[arg-type]
    assert (run / "predictions/a/b/00001.png").read_bytes() == b"two"
    assert _listing(run) == ["predictions", "predictions/a", "predictions/a/b",
                             "predictions/a/b/00000.png", "predictions/a/b/00001.png"]
    with open(tmp_path / "plain", "wb"):
        pass
    assert ((run / "predictions/a/b/00000.png").stat().st_mode & 0o777
            == (tmp_path / "plain").stat().st_mode & 0o777)
    # a folder removed behind the writer's back is an error, not a silent re-create
    import shutil

    shutil.rmtree(run / "predictions" / "a")
    with pytest.raises(FileNotFoundError):
        writer.write("predictions/a/b/00002.png", b"x")
    assert _listing(run) == ["predictions"]


def test_atomic_path_hands_a_named_file_that_replaces_the_target_only_on_success(
        tmp_path: Path) -> None:
    target = tmp_path / "sub" / "rec.rrd"
    with atomic_path(target, mode=0o640) as tmp:
        assert tmp.parent == target.parent and tmp != target and tmp.is_file()
        tmp.write_bytes(b"first")  # a writer that opens the file by its name
        assert not target.exists()
    assert target.read_bytes() == b"first"
    assert target.stat().st_mode & 0o777 == 0o640
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_bytes(b"half")
        raise RuntimeError("the writer failed")
    assert target.read_bytes() == b"first"
    assert sorted(p.name for p in target.parent.iterdir()) == ["rec.rrd"]
