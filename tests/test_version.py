"""The version and the checkout's commit: read from ``.git`` files, never by running git,
None (and no crash) outside a checkout."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

import ivos_bench
from ivos_bench import version
from ivos_bench.cli import main

SHA = "0123456789abcdef0123456789abcdef01234567"
OTHER = "fedcba9876543210fedcba9876543210fedcba98"


def _repo(root: Path, head: str = "ref: refs/heads/main\n") -> Path:
    git = root / ".git"
    (git / "refs" / "heads").mkdir(parents=True)
    (git / "HEAD").write_text(head)
    return git


def test_branch_detached_packed_and_worktree_heads_are_read(tmp_path: Path) -> None:
    loose = tmp_path / "loose"
    (_repo(loose) / "refs" / "heads" / "main").write_text(SHA + "\n")
    assert version.git_commit(loose) == SHA
    detached = tmp_path / "detached"
    _repo(detached, OTHER + "\n")
    assert version.git_commit(detached) == OTHER
    packed = tmp_path / "packed"
    git = _repo(packed, "ref: refs/heads/topic\n")
    (git / "packed-refs").write_text(f"# pack-refs with: peeled\n{OTHER} refs/heads/main\n"
                                     f"{SHA} refs/heads/topic\n")
    assert version.git_commit(packed) == SHA
    # a worktree: .git is a file naming its git dir, whose commondir holds the shared refs
    wt_git = git / "worktrees" / "wt"
    wt_git.mkdir(parents=True)
    (wt_git / "HEAD").write_text("ref: refs/heads/main\n")
    (wt_git / "commondir").write_text("../..\n")
    worktree = tmp_path / "worktree"
    worktree.mkdir()
    (worktree / ".git").write_text(f"gitdir: {wt_git}\n")
    assert version.git_commit(worktree) == OTHER


def test_no_checkout_or_unreadable_git_files_give_none(tmp_path: Path) -> None:
    assert version.git_commit(tmp_path) is None  # an installed package: no .git beside it
    _repo(tmp_path / "unborn")  # HEAD names a branch without commits
    assert version.git_commit(tmp_path / "unborn") is None
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / ".git").write_text("gitdir: /nonexistent/elsewhere\n")
    assert version.git_commit(tmp_path / "bad") is None
    garbage = tmp_path / "garbage"
    (_repo(garbage, "not a ref\n") / "refs" / "heads" / "main").write_bytes(b"\xff\xfe")
    assert version.git_commit(garbage) is None


def test_this_checkout_commit_matches_git() -> None:
    root = Path(ivos_bench.__file__).resolve().parents[1]
    git = shutil.which("git")
    if git is None or not (root / ".git").exists():
        pytest.skip("not a git checkout with git installed")
    out = subprocess.run([git, "-C", str(root), "rev-parse", "HEAD"], capture_output=True,
                         text=True, timeout=30, check=False)
    if out.returncode != 0:
        pytest.skip(f"git rev-parse failed: {out.stderr.strip()}")
    assert version.git_commit() == out.stdout.strip()


def test_version_line_and_cli_flag(monkeypatch: pytest.MonkeyPatch,
                                   capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setattr(version, "git_commit", lambda: SHA)
    line = f"ivos-bench {ivos_bench.__version__} (git 0123456, checkout)"
    assert version.version_line() == line
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out == line + "\n"
    monkeypatch.setattr(version, "git_commit", lambda: None)
    assert version.version_line() == f"ivos-bench {ivos_bench.__version__}"
