"""What every export does with a dataset file: copy it, or symlink it, into the output."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from ivos_bench.errors import IvosError
from ivos_bench.storage import AnyPath, StorePath


def place_frame(src: AnyPath, dst: Path, symlink: bool) -> None:
    """Copy ``src`` to ``dst`` (or symlink ``dst`` to ``src``'s absolute path), making the
    parent folders; ``dst`` lies inside an export's staging folder (``atomic_dir``). A
    frame in a store is downloaded (one read of that file); it cannot be symlinked."""
    dst.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(src, StorePath):
        if symlink:
            raise IvosError("cannot symlink a frame that is in a store; export without "
                            "--symlink to copy the frames", file=src)
        src.fs.get_file(src.path, str(dst))
    elif symlink:
        os.symlink(src.resolve(), dst)
    else:
        shutil.copyfile(src, dst)
