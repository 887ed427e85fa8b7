"""Which leaderboard folders ``show``, ``render`` and ``add`` use (docs/leaderboard.md).

Two sources of entries: the **shipped** entries, package data inside ivos-bench
(``ivos_bench/data/leaderboard/``, wherever and however it is installed), and **the
user's folder**, where ``add`` writes: ``--dir``, else ``$IVOS_BENCH_LEADERBOARD``, else
``<user data dir>/leaderboard`` (:func:`ivos_bench.resources.user_data_dir`). ``show`` and
``render`` merge the two; an entry id present in both is **the user's entry**: a
folder's entry replaces the shipped one of the same id (a re-measured or corrected
row), and the replaced ids are reported.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.leaderboard.store import StoredEntry, load_entries
from ivos_bench.resources import data_dir, user_data_dir
from ivos_bench.vocab import LEADERBOARD_ENTRIES

#: The environment variable that names the user's leaderboard folder.
LEADERBOARD_ENV = "IVOS_BENCH_LEADERBOARD"


def shipped_leaderboard_dir() -> Path:
    """The shipped entries' folder (package data; read-only for an installed package)."""
    return data_dir("leaderboard")


def user_leaderboard_dir() -> tuple[Path, str]:
    """The user's leaderboard folder when no ``--dir`` is given, and where that came from
    (``$IVOS_BENCH_LEADERBOARD`` or ``default``). The folder may not exist yet."""
    env = os.environ.get(LEADERBOARD_ENV, "")
    if env:
        return Path(env).expanduser(), f"${LEADERBOARD_ENV}"
    return user_data_dir() / "leaderboard", "default"


def resolve_folder(folder: str | Path | None) -> tuple[Path, bool]:
    """``(folder, explicit)``: the given folder, else :func:`user_leaderboard_dir`."""
    if folder is not None:
        return Path(folder), True
    return user_leaderboard_dir()[0], False


@dataclass(frozen=True)
class Board:
    """The merged entries (sorted by id) and the shipped ids the folder's entries replaced."""

    entries: list[StoredEntry]
    replaced: list[str]


def merge_entries(shipped: list[StoredEntry], mine: list[StoredEntry]) -> Board:
    """``shipped`` and ``mine`` merged by id; where both have an id, ``mine`` wins."""
    by_id = {e.id: e for e in shipped}
    replaced = sorted(e.id for e in mine if e.id in by_id)
    by_id.update((e.id, e) for e in mine)
    return Board([by_id[k] for k in sorted(by_id)], replaced)


def load_board(folder: str | Path | None = None, entries: str = "all") -> Board:
    """The entries ``show``/``render`` use: with ``entries="all"`` the shipped ones merged
    with ``folder``'s (default :func:`user_leaderboard_dir`), ``"shipped"`` only the
    shipped ones, ``"folder"`` only the folder's. An explicit ``folder`` that does not
    exist is an InputUnreadable; the default folder may be absent (nothing added yet),
    except for ``"folder"``."""
    if entries not in LEADERBOARD_ENTRIES:
        raise ValueError(f"entries must be one of {LEADERBOARD_ENTRIES}, not {entries!r}")
    path, explicit = resolve_folder(folder)
    shipped = load_entries(shipped_leaderboard_dir()) if entries != "folder" else []
    if entries == "shipped":
        return Board(shipped, [])
    if not path.is_dir() and not explicit and entries == "all":
        return Board(shipped, [])
    if not path.is_dir():
        raise InputUnreadable("no such leaderboard folder", file=path)
    return merge_entries(shipped, load_entries(path))


def writable_folder(folder: str | Path | None = None) -> Path:
    """Where ``add`` writes: ``folder``, else :func:`user_leaderboard_dir`. The shipped
    folder of an installed package is refused (IvosError); in a git checkout it is where
    maintainers add shipped entries, so it is allowed there."""
    path, _ = resolve_folder(folder)
    shipped = shipped_leaderboard_dir()
    if _same_folder(path, shipped) and not _in_checkout():
        raise IvosError("is the leaderboard shipped inside the installed ivos-bench package; "
                        "add entries to your own folder (--dir, $IVOS_BENCH_LEADERBOARD, or "
                        "the default user folder)", file=path)
    return path


def _same_folder(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve()
    except OSError:
        return False


def _in_checkout() -> bool:
    from ivos_bench import version

    return version.git_commit() is not None
