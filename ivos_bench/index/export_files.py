"""What every export does with a file: copy a dataset frame (or symlink it) into the
output, or write a file the export made. The output is a local staging folder
(``atomic_dir``) or a folder in a store (``ivos_bench.storage.output_dir``: one object
per file)."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.storage import AnyPath, StorePath


def place_frame(src: AnyPath, dst: AnyPath, symlink: bool) -> None:
    """Copy ``src`` to ``dst`` (or symlink ``dst`` to ``src``'s absolute path), making the
    parent folders; ``dst`` lies inside an export's output folder. A frame in a store is
    downloaded (one read of that file); it cannot be symlinked, nor can anything be
    symlinked into a store. A missing or unreadable frame is an InputUnreadable naming it."""
    if isinstance(dst, StorePath):
        if symlink:
            raise IvosError("cannot symlink into a store; export without --symlink to copy "
                            "the frames", file=dst)
        dst.write_bytes(read_frame(src))
        return
    dst.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(src, StorePath):
        if symlink:
            raise IvosError("cannot symlink a frame that is in a store; export without "
                            "--symlink to copy the frames", file=src)
        try:
            src.fs.get_file(src.path, str(dst))
        except FileNotFoundError:
            raise InputUnreadable("no such file (the index lists this frame)",
                                  file=src) from None
        except OSError as exc:
            raise InputUnreadable(f"cannot read the frame: {exc}", file=src) from exc
    elif symlink:
        os.symlink(src.resolve(), dst)
    else:
        shutil.copyfile(src, dst)


def read_frame(src: AnyPath) -> bytes:
    """The bytes of a dataset file, local or in a store; InputUnreadable naming it."""
    try:
        return src.read_bytes()
    except FileNotFoundError:
        raise InputUnreadable("no such file (the index lists this frame)", file=src) from None
    except OSError as exc:
        raise InputUnreadable(f"cannot read the frame: {exc}", file=src) from exc


def put_file(dst: AnyPath, data: bytes) -> None:
    """Write a file the export made at ``dst`` in its output folder: in the local staging
    folder (parents made), or one object in a store."""
    if isinstance(dst, Path):
        dst.parent.mkdir(parents=True, exist_ok=True)
        dst.write_bytes(data)
    else:
        dst.write_bytes(data)
