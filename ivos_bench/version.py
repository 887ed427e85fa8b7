"""The version of ivos-bench, in a leaf module so that every layer can record it
(``ivos_bench.__version__`` is the same string), and the git commit of a checkout.

The commit is read from the ``.git`` files beside the package folder (a checkout, an
editable install, a worktree); git itself is never run, so a machine without git, a
slow file system's ``git status`` or an installed package (no ``.git`` beside it) cost
nothing and never fail.
"""

from __future__ import annotations

import functools
import re
from pathlib import Path

__version__ = "0.1.0"

_SHA = re.compile(r"[0-9a-f]{40}")


def _git_dir(root: Path) -> Path | None:
    """``root/.git`` as a folder, or the folder a ``.git`` file (worktree) points to."""
    dot = root / ".git"
    if dot.is_dir():
        return dot
    if dot.is_file():
        text = dot.read_text(encoding="utf-8").strip()
        if text.startswith("gitdir:"):
            target = Path(text[len("gitdir:"):].strip())
            target = target if target.is_absolute() else root / target
            return target if target.is_dir() else None
    return None


def _resolve_ref(git_dir: Path, ref: str) -> str | None:
    common = git_dir
    if (git_dir / "commondir").is_file():  # a worktree: shared refs in the main .git
        common = git_dir / (git_dir / "commondir").read_text(encoding="utf-8").strip()
    for base in (git_dir, common):
        loose = base / ref
        if loose.is_file():
            sha = loose.read_text(encoding="utf-8").strip()
            return sha if _SHA.fullmatch(sha) else None
    packed = common / "packed-refs"
    if packed.is_file():
        for line in packed.read_text(encoding="utf-8").splitlines():
            sha, _, name = line.partition(" ")
            if name.strip() == ref and _SHA.fullmatch(sha):
                return sha
    return None


@functools.lru_cache(maxsize=8)
def git_commit(root: Path | None = None) -> str | None:
    """The full commit hash checked out in ``root`` (default: the folder holding the
    ``ivos_bench`` package, so a checkout or an editable install), or None when that is
    not a git checkout (an installed wheel) or its ``.git`` files cannot be read."""
    root = Path(__file__).resolve().parents[1] if root is None else root
    try:
        git_dir = _git_dir(root)
        if git_dir is None:
            return None
        head = (git_dir / "HEAD").read_text(encoding="utf-8").strip()
        if head.startswith("ref:"):
            return _resolve_ref(git_dir, head[len("ref:"):].strip())
        return head if _SHA.fullmatch(head) else None
    except (OSError, UnicodeDecodeError):
        return None


def version_line() -> str:
    """What ``ivos-bench --version`` prints: ``ivos-bench 0.1.0 (git 9acfbd5, checkout)``
    in a checkout, ``ivos-bench 0.1.0`` for an installed package."""
    commit = git_commit()
    return f"ivos-bench {__version__}" + (f" (git {commit[:7]}, checkout)" if commit else "")
