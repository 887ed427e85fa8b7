"""Atomic outputs: write to a temporary sibling, then rename into place.

An interrupted or failed write leaves whatever was at the destination before intact.
One file: :func:`write_bytes`/:func:`write_text`, :func:`atomic_open` to stream it, or
:func:`atomic_path` for a writer that takes a file name; many small files of one process:
:class:`AtomicWriter`; a folder: :func:`atomic_dir`.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO

from ivos_bench.errors import IvosError


def _read_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# Read once at import: os.umask can only be read by setting it, which races with threads.
_FILE_MODE = 0o666 & ~_read_umask()


@contextlib.contextmanager
def _replacing(tmp: str | Path, path: Path) -> Iterator[None]:
    """Move ``tmp`` onto ``path`` when the block succeeds; remove ``tmp`` when it raises."""
    try:
        yield
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


@contextlib.contextmanager
def atomic_open(path: str | Path, *, mode: int | None = _FILE_MODE) -> Iterator[BinaryIO]:
    """A binary file open for writing that becomes ``path`` when the block succeeds.

    It is a fresh temporary sibling of ``path`` (folders created as needed), closed and
    renamed onto ``path`` (``os.replace``) after the block; on any exception it is
    removed and ``path`` keeps what it held. ``mode``: the file's permission bits, by
    default what a plain ``open(path, "wb")`` gives (0o666 less the umask); None keeps
    ``mkstemp``'s private 0o600.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    with _replacing(tmp, path), os.fdopen(fd, "wb") as fh:
        yield fh
        if mode is not None:
            os.fchmod(fh.fileno(), mode)


@contextlib.contextmanager
def atomic_path(path: str | Path, *, mode: int = _FILE_MODE) -> Iterator[Path]:
    """The path of an empty temporary sibling of ``path`` that becomes ``path`` when the
    block succeeds, for writers that take a file name (e.g. rerun's file sink).

    Like :func:`atomic_open`: folders are created as needed, the file gets ``mode``
    (default: 0o666 less the umask) and, on any exception, is removed while ``path``
    keeps what it held. OSError creating it propagates.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    with _replacing(tmp, path):
        os.fchmod(fd, mode)
        os.close(fd)
        yield Path(tmp)


def write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temp file in the same folder + ``os.replace``).

    The file gets the mode a plain ``open(path, "wb")`` would give (0o666 less the umask),
    not ``mkstemp``'s private 0o600.
    """
    with atomic_open(path) as fh:
        fh.write(data)


class AtomicWriter:
    """Atomic writes of many small files below ``root``, for one process that owns it.

    Each file is written to ``.<name>.<pid>.tmp`` beside it, then renamed into place, so a
    reader sees the old file or the whole new one; a failed write removes its temporary
    file. Folders are created once per writer; the fixed temporary name (no ``mkstemp``)
    assumes no other process writes the same files. Files get ``open``'s usual mode.
    """

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)
        self._made: set[Path] = set()
        self._suffix = f".{os.getpid()}.tmp"

    def write(self, rel: str | Path, data: bytes) -> Path:
        """Write ``data`` to ``root / rel`` atomically; returns that path."""
        path = self.root / rel
        folder = path.parent
        if folder not in self._made:
            folder.mkdir(parents=True, exist_ok=True)
            self._made.add(folder)
        tmp = folder / f".{path.name}{self._suffix}"
        with _replacing(tmp, path), open(tmp, "wb") as fh:
            fh.write(data)
        return path


def write_text(path: str | Path, text: str) -> None:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    write_bytes(path, text.encode("utf-8"))


def _is_empty_dir(path: Path) -> bool:
    return path.is_dir() and not any(path.iterdir())


@contextlib.contextmanager
def atomic_dir(dest: str | Path, *, force: bool = False) -> Iterator[Path]:
    """Build a folder in a temporary sibling and move it to ``dest`` when the block succeeds.

    ``dest`` that exists and is not empty is refused unless ``force``; with ``force`` the
    old folder is replaced only after the new one is complete. On any exception the
    temporary folder is removed and ``dest`` is left as it was.
    """
    dest = Path(dest)
    if dest.exists() and not dest.is_dir():
        raise IvosError("exists and is not a folder", file=dest)
    if dest.exists() and not _is_empty_dir(dest) and not force:
        raise IvosError("exists and is not empty (use --force to replace it)", file=dest)
    dest.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{dest.name}.", suffix=".partial", dir=dest.parent))
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    old: Path | None = None
    if dest.exists():
        old = dest.with_name(f".{dest.name}.old-{os.getpid()}")
        shutil.rmtree(old, ignore_errors=True)
        os.replace(dest, old)
    os.replace(tmp, dest)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
