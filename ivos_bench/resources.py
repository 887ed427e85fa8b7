"""Where ivos-bench reads its shipped data and keeps the user's: package data, the
platform's user data and cache folders.

The shipped data lives inside the package, ``ivos_bench/data/<name>/`` (``splits`` and
``leaderboard``), and is reached through :mod:`importlib.resources`, so a checkout, an
editable install, a wheel in a venv, ``pip install --user``, a relocated environment and
a zipped install all read the same files. Where the package is not a folder on disk (a
zip), :func:`data_dir` extracts the folder once into the user cache and returns the copy.
"""

from __future__ import annotations

import hashlib
import os
import sys
from importlib.resources import files
from pathlib import Path
from typing import TYPE_CHECKING

from ivos_bench.atomic import atomic_dir
from ivos_bench.errors import IvosError

if TYPE_CHECKING:
    from importlib.resources.abc import Traversable

#: The data folders the project ships, under ``ivos_bench/data/``.
DATA_FOLDERS = ("splits", "leaderboard")
#: The folder name used under the platform's user data and cache folders.
APP_NAME = "ivos-bench"


def data_files(name: str) -> Traversable:
    """The shipped data folder ``name`` (one of :data:`DATA_FOLDERS`) as an
    :mod:`importlib.resources` traversable; it may not exist (a broken install)."""
    if name not in DATA_FOLDERS:
        raise ValueError(f"unknown data folder {name!r} (known: {', '.join(DATA_FOLDERS)})")
    return files("ivos_bench").joinpath("data", name)


def data_dir(name: str) -> Path:
    """A folder on disk holding the shipped data folder ``name``: the package's own folder
    when the package is on disk, else (a zipped install) a copy extracted once to
    ``<user cache>/package-data/<content hash>/<name>``. IvosError when the installed
    package lacks it."""
    res = data_files(name)
    if not res.is_dir():
        raise IvosError(f"the shipped data folder {name}/ is missing from the installed "
                        f"package (looked in {res}); reinstall ivos-bench")
    if isinstance(res, Path):
        return res
    return _extracted(res, name)


def _walk(res: Traversable, rel: str = "") -> list[tuple[str, Traversable]]:
    out: list[tuple[str, Traversable]] = []
    for child in sorted(res.iterdir(), key=lambda c: c.name):
        path = f"{rel}{child.name}"
        if child.is_dir():
            out.extend(_walk(child, f"{path}/"))
        elif child.is_file():
            out.append((path, child))
    return out


def _extracted(res: Traversable, name: str) -> Path:
    members = [(rel, child.read_bytes()) for rel, child in _walk(res)]
    digest = hashlib.sha256()
    for rel, data in members:
        digest.update(rel.encode() + b"\0" + hashlib.sha256(data).digest())
    dest = user_cache_dir() / "package-data" / digest.hexdigest()[:16] / name
    if dest.is_dir():
        return dest
    try:
        with atomic_dir(dest) as tmp:
            for rel, data in members:
                out = tmp / rel
                out.parent.mkdir(parents=True, exist_ok=True)
                out.write_bytes(data)
    except (IvosError, OSError):
        if not dest.is_dir():  # not another process having extracted it meanwhile
            raise
    return dest


def _platform_base(kind: str) -> Path:
    home = Path.home()
    if sys.platform == "win32":
        local = os.environ.get("LOCALAPPDATA")
        base = Path(local) if local else home / "AppData" / "Local"
        return base / APP_NAME / "Cache" if kind == "cache" else base / APP_NAME
    if sys.platform == "darwin":
        lib = home / "Library"
        return (lib / "Caches" if kind == "cache" else lib / "Application Support") / APP_NAME
    var, fallback = (("XDG_CACHE_HOME", home / ".cache") if kind == "cache"
                     else ("XDG_DATA_HOME", home / ".local" / "share"))
    value = os.environ.get(var, "")
    return (Path(value) if os.path.isabs(value) else fallback) / APP_NAME


def user_data_dir() -> Path:
    """The platform's per-user data folder for ivos-bench (not created): Linux and other
    POSIX ``$XDG_DATA_HOME/ivos-bench`` (default ``~/.local/share/ivos-bench``), macOS
    ``~/Library/Application Support/ivos-bench``, Windows ``%LOCALAPPDATA%\\ivos-bench``."""
    return _platform_base("data")


def user_cache_dir() -> Path:
    """The platform's per-user cache folder for ivos-bench (not created): Linux and other
    POSIX ``$XDG_CACHE_HOME/ivos-bench`` (default ``~/.cache/ivos-bench``), macOS
    ``~/Library/Caches/ivos-bench``, Windows ``%LOCALAPPDATA%\\ivos-bench\\Cache``."""
    return _platform_base("cache")
