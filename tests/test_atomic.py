"""Atomic outputs: a failed write leaves what was there before."""

from __future__ import annotations

from pathlib import Path

import pytest

from ivos_bench.atomic import atomic_dir, write_bytes, write_text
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
