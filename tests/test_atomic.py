"""Atomic outputs: a failed write leaves what was there before."""

from __future__ import annotations

import os
import stat
from collections.abc import Iterator
from pathlib import Path
from typing import Any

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


def _listing(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


def test_interrupted_writes_leave_the_old_file_and_no_temp(tmp_path: Path,
                                                           monkeypatch: pytest.MonkeyPatch) -> None:
    from ivos_bench import atomic

    write_text(tmp_path / "a.txt", "old")
    writer = AtomicWriter(tmp_path)
    writer.write("sub/b.bin", b"old")
    writer.sync()

    def interrupted(src: object, dst: object) -> None:
        raise KeyboardInterrupt  # e.g. Ctrl-C just before the rename

    monkeypatch.setattr(atomic.os, "replace", interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_bytes(tmp_path / "a.txt", b"new")
    writer.write("sub/b.bin", b"new")
    writer.write("sub/c.bin", b"new")
    with pytest.raises(KeyboardInterrupt):
        writer.sync()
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


def test_atomic_writer_stages_files_until_sync_and_cleans_up(tmp_path: Path) -> None:
    writer = AtomicWriter(tmp_path / "run")
    assert writer.write("predictions/a/b/00000.png", b"one") == (
        tmp_path / "run" / "predictions" / "a" / "b" / "00000.png")
    writer.write("predictions/a/b/00001.png", b"two")
    writer.write(Path("predictions/a/b/00000.png"), b"three")  # staged again: replaced
    run = tmp_path / "run"
    assert not (run / "predictions/a/b/00000.png").exists()  # nothing visible before sync
    writer.sync()
    assert (run / "predictions/a/b/00000.png").read_bytes() == b"three"
    assert (run / "predictions/a/b/00001.png").read_bytes() == b"two"
    writer.write("predictions/a/b/00001.png", b"new")
    writer.sync()
    assert (run / "predictions/a/b/00001.png").read_bytes() == b"new"
    with pytest.raises(TypeError):
        writer.write("predictions/a/b/00001.png", "not bytes")  # type: ignore[arg-type]
    writer.sync()
    assert (run / "predictions/a/b/00001.png").read_bytes() == b"new"
    assert _listing(run) == ["predictions", "predictions/a", "predictions/a/b",
                             "predictions/a/b/00000.png", "predictions/a/b/00001.png"]
    # a folder removed behind the writer's back is an error, not a silent re-create
    import shutil

    shutil.rmtree(run / "predictions" / "a")
    with pytest.raises(FileNotFoundError):
        writer.write("predictions/a/b/00002.png", b"x")
    writer.sync()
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


# ------------------------------------------------------------------ modes and the umask


@pytest.fixture(params=[0o022, 0o077, 0o002], ids=lambda m: f"umask-{m:03o}")
def umask(request: pytest.FixtureRequest) -> Iterator[int]:
    """Run the test under this umask (set after ivos_bench.atomic was imported), then
    restore the previous one."""
    old = os.umask(request.param)
    try:
        yield request.param
    finally:
        os.umask(old)


def _mode(path: Path) -> int:
    return path.stat().st_mode & 0o777


def test_every_helper_gives_files_and_folders_the_umask_modes(tmp_path: Path,
                                                              umask: int) -> None:
    file_mode, dir_mode = 0o666 & ~umask, 0o777 & ~umask
    write_bytes(tmp_path / "new" / "a.bin", b"x")
    write_text(tmp_path / "b.txt", "x")
    with atomic_open(tmp_path / "c.zip") as fh:
        fh.write(b"x")
    with atomic_path(tmp_path / "d.rrd") as tmp:
        tmp.write_bytes(b"x")
    writer = AtomicWriter(tmp_path / "run")
    writer.write("predictions/seq/a/00000.png", b"x")
    writer.sync()
    with atomic_dir(tmp_path / "tree") as tmp:
        (tmp / "sub" / "deeper").mkdir(parents=True)
        (tmp / "sub" / "deeper" / "f.txt").write_text("x")
        write_text(tmp / "meta" / "info.json", "{}")
    files = [tmp_path / "new" / "a.bin", tmp_path / "b.txt", tmp_path / "c.zip",
             tmp_path / "d.rrd", tmp_path / "run/predictions/seq/a/00000.png",
             tmp_path / "tree/sub/deeper/f.txt", tmp_path / "tree/meta/info.json"]
    folders = [tmp_path / "new", tmp_path / "run", tmp_path / "run/predictions",
               tmp_path / "run/predictions/seq/a", tmp_path / "tree", tmp_path / "tree/sub",
               tmp_path / "tree/sub/deeper", tmp_path / "tree/meta"]
    assert {str(p.relative_to(tmp_path)): _mode(p) for p in files} == {
        str(p.relative_to(tmp_path)): file_mode for p in files}
    assert {str(p.relative_to(tmp_path)): _mode(p) for p in folders} == {
        str(p.relative_to(tmp_path)): dir_mode for p in folders}


def test_an_explicit_mode_is_kept_whatever_the_umask(tmp_path: Path, umask: int) -> None:
    with atomic_open(tmp_path / "private", mode=0o600) as fh:
        fh.write(b"x")
    with atomic_path(tmp_path / "shared", mode=0o644) as tmp:
        tmp.write_bytes(b"x")
    assert (_mode(tmp_path / "private"), _mode(tmp_path / "shared")) == (0o600, 0o644)


def test_the_umask_is_never_changed(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Reading the umask means setting it, which races with other threads' file creation."""
    def refuse(mask: int) -> int:
        raise AssertionError("os.umask called")

    monkeypatch.setattr(os, "umask", refuse)
    write_bytes(tmp_path / "a", b"x")
    with atomic_dir(tmp_path / "d") as tmp:
        (tmp / "f").write_text("x")
    AtomicWriter(tmp_path / "w").write("x/y", b"z")


# ------------------------------------------------------------------ durability


class _Journal:
    """Records fsyncs (as the inode and whether a folder) and renames (as the inode moved,
    then the destination), in order."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        from ivos_bench import atomic

        self.events: list[tuple[str, int, str]] = []
        real_fsync, real_replace = os.fsync, os.replace

        def fsync(fd: int) -> None:
            st = os.fstat(fd)
            self.events.append(("fsync", st.st_ino, "dir" if stat.S_ISDIR(st.st_mode)
                                else "file"))
            real_fsync(fd)

        def replace(src: str | os.PathLike[str], dst: str | os.PathLike[str]) -> None:
            self.events.append(("replace", os.stat(src).st_ino, str(dst)))
            real_replace(src, dst)

        monkeypatch.setattr(atomic.os, "fsync", fsync)
        monkeypatch.setattr(atomic.os, "replace", replace)

    def check_file(self, path: Path) -> None:
        """The file's data was fsynced before its rename, its folder after it."""
        ino, folder = path.stat().st_ino, path.parent.stat().st_ino
        renamed = self.events.index(("replace", ino, str(path)))
        assert ("fsync", ino, "file") in self.events[:renamed]
        assert ("fsync", folder, "dir") in self.events[renamed:]


def test_single_files_are_fsynced_before_the_rename_and_the_folder_after(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    journal = _Journal(monkeypatch)
    write_bytes(tmp_path / "a.bin", b"a")
    with atomic_open(tmp_path / "b.zip") as fh:
        fh.write(b"b")
    with atomic_path(tmp_path / "c.rrd") as tmp:
        tmp.write_bytes(b"c")  # written by name, closed by the writer
    for name in ("a.bin", "b.zip", "c.rrd"):
        journal.check_file(tmp_path / name)


def test_atomic_writer_sync_fsyncs_each_file_before_its_rename_then_the_folders(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    journal = _Journal(monkeypatch)
    writer = AtomicWriter(tmp_path / "run")
    paths = [writer.write(f"predictions/s/{i:05d}.png", b"x") for i in range(20)]
    assert journal.events == []  # staging alone neither fsyncs nor renames
    writer.sync()
    renames = [i for i, e in enumerate(journal.events) if e[0] == "replace"]
    for path in paths:
        assert ("fsync", path.stat().st_ino, "file") in journal.events[:renames[0]]
    # after the renames: the folder the files are in and the parent of each folder created
    after = sorted(journal.events[renames[-1] + 1:])
    assert after == sorted(("fsync", (tmp_path / p).stat().st_ino, "dir") for p in
                           ("run/predictions/s", "run/predictions", "run", "."))
    count = len(journal.events)
    writer.sync()
    assert len(journal.events) == count  # nothing staged, nothing to flush


def test_atomic_dir_fsyncs_the_whole_tree_before_the_rename(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    journal = _Journal(monkeypatch)
    with atomic_dir(tmp_path / "tree") as tmp:
        (tmp / "a" / "b").mkdir(parents=True)
        for i in range(30):  # more files than fsync threads
            (tmp / "a" / "b" / f"f{i}").write_bytes(b"x")
        (tmp / "g").write_bytes(b"y")
    tree = tmp_path / "tree"
    renamed = journal.events.index(("replace", tree.stat().st_ino, str(tree)))
    for p in (*(tree / "a/b").iterdir(), tree / "g"):
        assert ("fsync", p.stat().st_ino, "file") in journal.events[:renamed]
    for p in (tree / "a/b", tree / "a", tree):
        assert ("fsync", p.stat().st_ino, "dir") in journal.events[:renamed]
    assert ("fsync", tmp_path.stat().st_ino, "dir") in journal.events[renamed:]


def _fsync_threads() -> set[int]:
    import threading

    return {t.ident or 0 for t in threading.enumerate() if t.name.startswith("ivos-fsync")}


def test_batches_share_the_process_fsync_threads_and_a_failed_fsync_is_raised(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from ivos_bench import atomic

    writer = AtomicWriter(tmp_path / "run")
    for batch in range(3):
        for i in range(20):
            writer.write(f"s{batch}/{i:05d}.png", b"x")
        writer.sync()
        if batch == 0:
            first = _fsync_threads()
    assert first and _fsync_threads() == first  # started once, not per batch
    assert len(first) <= atomic.SYNC_THREADS
    real = os.fsync
    synced: list[int] = []

    def failing(fd: int) -> None:
        synced.append(fd)
        if len(synced) == 3:
            raise OSError(5, "Input/output error")
        real(fd)

    monkeypatch.setattr(atomic.os, "fsync", failing)
    for i in range(20):
        writer.write(f"bad/{i:05d}.png", b"x")
    with pytest.raises(OSError, match="Input/output"):
        writer.sync()
    assert len(synced) == 20  # every fsync ran before the error was raised
    assert not (tmp_path / "run" / "bad").exists() or not any((tmp_path / "run" / "bad").iterdir())


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_a_forked_child_syncs_with_threads_of_its_own(tmp_path: Path) -> None:
    import threading

    from ivos_bench import atomic

    pool = atomic._sync_threads()
    started = threading.Barrier(atomic.SYNC_THREADS + 1)
    for _ in range(atomic.SYNC_THREADS):  # every fsync thread of the parent started
        pool.submit(started.wait)
    started.wait()
    pid = os.fork()
    if pid == 0:  # the child: its copy of the pool has no threads; a sync must not hang
        code = 1
        try:
            child = AtomicWriter(tmp_path / "child")
            for i in range(10):
                child.write(f"{i}.png", b"x")
            child.sync()
            code = 0
        finally:
            os._exit(code)
    import time

    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            break
        time.sleep(0.05)
    else:
        os.kill(pid, 9)
        pytest.fail("the forked child's sync hung")
    assert os.waitstatus_to_exitcode(status) == 0
    assert sorted(p.name for p in (tmp_path / "child").iterdir()) == sorted(
        f"{i}.png" for i in range(10))


def test_atomic_writer_writes_short_writes_whole_and_syncs_without_a_stat_per_file(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The writer loops over short ``os.write``s (it writes through ``os`` calls, not a
    file object), gives ``open(path, "wb")``'s mode, and its sync fsyncs the staged files
    and folders without asking which are folders (it knows)."""
    from ivos_bench import atomic

    real_write = os.write
    monkeypatch.setattr(atomic.os, "write", lambda fd, data: real_write(fd, bytes(data)[:3]))
    writer = AtomicWriter(tmp_path / "run")
    payload = bytes(range(256)) * 5
    for i in range(3):
        writer.write(f"predictions/s/{i:05d}.png", payload[i:])
    monkeypatch.undo()
    looked_up: list[object] = []
    synced: list[int] = []
    real_isdir, real_fsync = os.path.isdir, os.fsync

    def isdir(path: str) -> bool:
        looked_up.append(path)
        return real_isdir(path)

    def fsync(fd: int) -> None:
        synced.append(fd)
        real_fsync(fd)

    monkeypatch.setattr(atomic.os.path, "isdir", isdir)
    monkeypatch.setattr(atomic.os, "fsync", fsync)
    writer.sync()
    assert looked_up == []
    # the files; the folders written into or created: s, predictions, run, tmp_path
    assert len(synced) == 3 + 4
    folder = tmp_path / "run" / "predictions" / "s"
    for i in range(3):
        path = folder / f"{i:05d}.png"
        assert path.read_bytes() == payload[i:]
        umask = os.umask(0)
        os.umask(umask)
        assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask
    assert sorted(p.name for p in folder.iterdir()) == ["00000.png", "00001.png", "00002.png"]


def test_a_batch_takes_one_task_per_fsync_thread_and_raises_the_first_error_in_order(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """60 files are fsynced by at most SYNC_THREADS tasks (not a task each), every one of
    them; of several failures, the first file's error is raised."""
    from ivos_bench import atomic

    pool = atomic._sync_threads()
    submitted: list[object] = []

    class Counting:
        def submit(self, fn: Any, *args: Any) -> Any:
            submitted.append(fn)
            return pool.submit(fn, *args)

    monkeypatch.setattr(atomic, "_sync_threads", lambda: Counting())
    paths = []
    for i in range(60):
        paths.append(tmp_path / f"{i:02d}.bin")
        paths[-1].write_bytes(b"x")
    synced: list[str] = []
    real = atomic._fsync_path

    def fsync_path(path: str | Path, is_dir: bool | None = None) -> None:
        synced.append(str(path))
        if Path(path).name in ("07.bin", "41.bin"):
            raise OSError(5, f"Input/output error on {Path(path).name}")
        real(path, is_dir)

    monkeypatch.setattr(atomic, "_fsync_path", fsync_path)
    with pytest.raises(OSError, match=r"on 07\.bin"):
        atomic._fsync_all(paths, is_dir=False)
    assert 1 <= len(submitted) <= atomic.SYNC_THREADS
    assert sorted(synced) == sorted(str(p) for p in paths)  # every one, once
