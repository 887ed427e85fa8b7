"""Atomic, durable outputs: write to a temporary sibling, fsync it, rename it into place,
fsync the folder.

An interrupted or failed write leaves whatever was at the destination before intact, and
once a call returns its output survives a crash. One file: :func:`write_bytes`/
:func:`write_text`, :func:`atomic_open` to stream it, or :func:`atomic_path` for a writer
that takes a file name; many small files of one process: :class:`AtomicWriter`; a folder:
:func:`atomic_dir`. Every project output is written through one of them.

Modes: outputs get what plain ``open(path, "wb")`` and ``mkdir`` give, files
``0o666 & ~umask`` and folders ``0o777 & ~umask``. The temporary files and folders are
created with those requested modes and the kernel applies the process's umask as it is at
that moment, so the umask is never read (reading it means setting it, which races with
other threads) and a umask changed after import is honoured.
"""

from __future__ import annotations

import contextlib
import errno
import os
import secrets
import shutil
import threading
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, BinaryIO

if TYPE_CHECKING:
    from concurrent.futures import ThreadPoolExecutor

from ivos_bench.errors import IvosError

_NEW_FILE = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0)
#: ``open(path, "wb")``'s flags.
_WRITE_FILE = (os.O_WRONLY | os.O_CREAT | os.O_TRUNC | getattr(os, "O_CLOEXEC", 0)
               | getattr(os, "O_BINARY", 0))
_TRIES = 100


def _siblings(path: Path, suffix: str) -> Iterator[Path]:
    """Fresh hidden names beside ``path`` (``.<name>.<random><suffix>``)."""
    for _ in range(_TRIES):
        yield path.with_name(f".{path.name}.{secrets.token_hex(4)}{suffix}")


def _new_temp_file(path: Path) -> tuple[int, Path]:
    """Create an empty temporary sibling of ``path`` as ``open(.., "xb")`` would (mode
    0o666 less the umask); returns its descriptor and path."""
    for tmp in _siblings(path, ".tmp"):
        with contextlib.suppress(FileExistsError):
            return os.open(tmp, _NEW_FILE, 0o666), tmp
    raise FileExistsError(errno.EEXIST, "no free temporary name", str(path))


def _new_temp_dir(path: Path) -> Path:
    """Create an empty temporary sibling folder of ``path`` as ``mkdir`` would (mode 0o777
    less the umask, not ``mkdtemp``'s 0o700)."""
    for tmp in _siblings(path, ".partial"):
        with contextlib.suppress(FileExistsError):
            os.mkdir(tmp, 0o777)
            return tmp
    raise FileExistsError(errno.EEXIST, "no free temporary name", str(path))


def _fsync_path(path: str | Path, is_dir: bool | None = None) -> None:
    """Flush the file or folder ``path`` to disk (for a folder: its entries, so that a
    rename into it survives a crash). Folders are skipped on Windows, which cannot open
    them, and on filesystems that do not fsync folders (EINVAL, ENOTSUP). ``is_dir``:
    whether it is a folder, when the caller knows (None: looked up)."""
    if is_dir is None:
        is_dir = os.path.isdir(path)
    if is_dir and os.name == "nt":
        return
    fd = os.open(path, os.O_RDONLY | (getattr(os, "O_DIRECTORY", 0) if is_dir else 0))
    try:
        os.fsync(fd)
    except OSError as exc:
        if not is_dir or exc.errno not in (errno.EINVAL, errno.ENOTSUP):
            raise
    finally:
        os.close(fd)


#: Threads that fsync a batch of files: concurrent fsyncs share the filesystem's journal
#: commits (measured on ext4: a synthetic world's 1265 files took 3 to 5 s one by one, 0.3
#: to 1 s on 8 threads).
SYNC_THREADS = 8
_sync_pool: ThreadPoolExecutor | None = None
_sync_pool_lock = threading.Lock()


def _sync_threads() -> ThreadPoolExecutor:
    """The process's fsync threads, started once (a batch per unit of a run started 8
    threads twice before: 1-2 ms of CPU each time on a busy machine)."""
    from concurrent.futures import ThreadPoolExecutor

    global _sync_pool
    with _sync_pool_lock:
        if _sync_pool is None:
            _sync_pool = ThreadPoolExecutor(SYNC_THREADS, thread_name_prefix="ivos-fsync")
        return _sync_pool


def _forget_sync_threads() -> None:
    # a forked child has none of its parent's threads: it starts its own
    global _sync_pool, _sync_pool_lock
    _sync_pool, _sync_pool_lock = None, threading.Lock()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_sync_threads)


def _fsync_all(paths: Sequence[str | Path], is_dir: bool | None = None) -> None:
    """:func:`_fsync_path` each of ``paths`` (``is_dir``: all folders, all files, or
    None: each looked up) on :data:`SYNC_THREADS` threads; the first error is raised once
    all are done."""
    if len(paths) <= 1:
        for p in paths:
            _fsync_path(p, is_dir)
        return
    from concurrent.futures import wait

    # one task per thread, each taking the next path until none is left (a task per path
    # cost a hand-off, and a wake-up, per file of a run)
    todo = iter(enumerate(paths))
    errors: list[tuple[int, BaseException]] = []

    def drain() -> None:
        for i, p in todo:
            try:
                _fsync_path(p, is_dir)
            except BaseException as exc:  # raised once all are done
                errors.append((i, exc))

    pool = _sync_threads()
    futures = [pool.submit(drain) for _ in range(min(SYNC_THREADS, len(paths)))]
    wait(futures)
    for f in futures:
        f.result()
    if errors:
        raise min(errors, key=lambda e: e[0])[1]  # the first in the order of paths


@contextlib.contextmanager
def _replacing(tmp: Path, path: Path) -> Iterator[None]:
    """Move ``tmp`` onto ``path`` when the block succeeds, then fsync the folder; remove
    ``tmp`` when it raises."""
    try:
        yield
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    _fsync_path(path.parent)


@contextlib.contextmanager
def atomic_open(path: str | Path, *, mode: int | None = None) -> Iterator[BinaryIO]:
    """A binary file open for writing that becomes ``path`` when the block succeeds.

    It is a fresh temporary sibling of ``path`` (folders created as needed), fsynced,
    closed and renamed onto ``path`` (``os.replace``) after the block, then the folder is
    fsynced; on any exception it is removed and ``path`` keeps what it held. ``mode``: the
    file's permission bits; None (default) gives what ``open(path, "wb")`` gives, 0o666
    less the umask.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = _new_temp_file(path)
    with _replacing(tmp, path), os.fdopen(fd, "wb") as fh:
        yield fh
        if mode is not None:
            os.fchmod(fh.fileno(), mode)
        fh.flush()
        os.fsync(fh.fileno())


@contextlib.contextmanager
def atomic_path(path: str | Path, *, mode: int | None = None) -> Iterator[Path]:
    """The path of an empty temporary sibling of ``path`` that becomes ``path`` when the
    block succeeds, for writers that take a file name (e.g. rerun's file sink); the writer
    must have closed it when the block ends.

    Like :func:`atomic_open`: folders are created as needed, the file gets ``mode``
    (None: 0o666 less the umask), is fsynced before the rename and its folder after it,
    and on any exception it is removed while ``path`` keeps what it held. OSError
    creating it propagates.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = _new_temp_file(path)
    with _replacing(tmp, path):
        try:
            if mode is not None:
                os.fchmod(fd, mode)
        finally:
            os.close(fd)
        yield tmp
        _fsync_path(tmp)


def write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically and durably (:func:`atomic_open`); the file
    gets the mode ``open(path, "wb")`` gives (0o666 less the umask)."""
    with atomic_open(path) as fh:
        fh.write(data)


def write_text(path: str | Path, text: str) -> None:
    """Write UTF-8 ``text`` to ``path`` atomically and durably."""
    write_bytes(path, text.encode("utf-8"))


class AtomicWriter:
    """Atomic, durable writes of many small files below ``root``, for one process that
    owns it, in batches: :meth:`write` stages a file, :meth:`sync` publishes the batch.

    :meth:`write` writes the data to ``.<name>.<pid>.tmp`` beside its path; :meth:`sync`
    fsyncs every staged file (on :data:`SYNC_THREADS` threads: concurrent fsyncs share
    the journal's commits, about half the cost of one fsync after another for a run's
    PNGs), renames each onto its path and fsyncs the folders written into or created. So
    a reader sees the old file or the whole new one, and what :meth:`sync` published
    survives a crash: call it before recording that the files are there (the harness:
    once per unit, before run.json). Folders are created once per writer; the fixed
    temporary name (no random part) assumes no other process writes the same files.
    Files and folders get ``open``'s and ``mkdir``'s usual modes (the umask applies).
    """

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)
        self._made: dict[Path, str] = {}  # folder -> its path as text
        self._dirty: set[Path] = set()
        self._staged: dict[Path, str] = {}  # path -> its temporary sibling
        self._suffix = f".{os.getpid()}.tmp"

    def write(self, rel: str | Path, data: bytes) -> Path:
        """Stage ``data`` for ``root / rel`` (its temporary sibling is written now, renamed
        by :meth:`sync`); returns that path. Staging a path again replaces its data. A
        failed write removes the temporary file."""
        path = self.root / rel
        folder = path.parent
        where = self._made.get(folder)
        if where is None:
            missing = folder
            while not missing.exists():  # each folder created here is a new entry
                self._dirty.add(missing.parent)
                missing = missing.parent
            folder.mkdir(parents=True, exist_ok=True)
            where = self._made[folder] = os.fspath(folder)
        # the temporary name as text and os-level I/O: a run writes a file per frame
        tmp = os.path.join(where, f".{path.name}{self._suffix}")
        self._staged.pop(path, None)
        try:
            fd = os.open(tmp, _WRITE_FILE, 0o666)
            try:
                view = memoryview(data)
                while view:
                    view = view[os.write(fd, view):]
            finally:
                os.close(fd)
        except BaseException:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
            raise
        self._staged[path] = tmp
        return path

    def sync(self) -> None:
        """Publish the staged files: fsync them, rename each into place, fsync the folders.
        On any exception the files not yet renamed are removed (the batch is lost, as an
        interrupted write is); those renamed stay."""
        staged, self._staged = self._staged, {}
        try:
            _fsync_all(list(staged.values()), is_dir=False)
            for path in list(staged):
                os.replace(staged[path], path)
                del staged[path]
                self._dirty.add(path.parent)
            _fsync_all(sorted(self._dirty), is_dir=True)
            self._dirty.clear()
        except BaseException:
            for tmp in staged.values():
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(tmp)
            raise


def _is_empty_dir(path: Path) -> bool:
    return path.is_dir() and not any(path.iterdir())


def _sync_tree(root: Path) -> None:
    """Fsync every file and folder below ``root`` and ``root`` itself (links skipped)."""
    paths: list[str] = []
    for folder, _, files in os.walk(root):
        paths.append(folder)
        paths.extend(p for p in (os.path.join(folder, n) for n in files)
                     if not os.path.islink(p))
    _fsync_all(paths)


@contextlib.contextmanager
def atomic_dir(dest: str | Path, *, force: bool = False) -> Iterator[Path]:
    """Build a folder in a temporary sibling and move it to ``dest`` when the block succeeds.

    ``dest`` that exists and is not empty is refused unless ``force``; with ``force`` the
    old folder is replaced only after the new one is complete. On any exception the
    temporary folder is removed and ``dest`` is left as it was. The temporary folder gets
    ``mkdir``'s mode (0o777 less the umask), as do folders made inside it with ``mkdir``;
    every file and folder of the tree is fsynced before the rename, the parent after it.
    """
    dest = Path(dest)
    if dest.exists() and not dest.is_dir():
        raise IvosError("exists and is not a folder", file=dest)
    if dest.exists() and not _is_empty_dir(dest) and not force:
        raise IvosError("exists and is not empty (use --force to replace it)", file=dest)
    dest.parent.mkdir(parents=True, exist_ok=True)
    tmp = _new_temp_dir(dest)
    try:
        yield tmp
        _sync_tree(tmp)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    old: Path | None = None
    if dest.exists():
        old = dest.with_name(f".{dest.name}.old-{os.getpid()}")
        shutil.rmtree(old, ignore_errors=True)
        os.replace(dest, old)
    os.replace(tmp, dest)
    _fsync_path(dest.parent)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
