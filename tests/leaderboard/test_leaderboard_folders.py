"""The shipped entries and the user's folder: where each is, how they merge (the user's
entry wins an id in both), where `add` writes and what it refuses."""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import pytest
from cli_main import run_main

from ivos_bench import version
from ivos_bench.leaderboard import folders
from ivos_bench.leaderboard.store import load_entries
from ivos_bench.resources import data_dir

SHIPPED = data_dir("leaderboard")
BASELINE = "reported--ivos--hri--baseline"


@pytest.fixture
def user_home(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """An empty user data folder (Linux rules) and no $IVOS_BENCH_LEADERBOARD."""
    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    monkeypatch.delenv(folders.LEADERBOARD_ENV, raising=False)
    return tmp_path / "data" / "ivos-bench" / "leaderboard"


def _user_board(folder: Path) -> Path:
    """A folder with a corrected copy of a shipped entry (same id) and one new entry."""
    folder.mkdir(parents=True)
    corrected = json.loads((SHIPPED / f"{BASELINE}.json").read_text())
    corrected["scores"]["scale"]["mIoU"] = 99.5
    (folder / f"{BASELINE}.json").write_text(json.dumps(corrected))
    new = dict(corrected, name="Mine")
    (folder / "reported--ivos--hri--mine.json").write_text(json.dumps(new))
    return folder


def test_the_user_folder_is_the_env_variable_else_the_user_data_folder(
        user_home: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    assert folders.user_leaderboard_dir() == (user_home, "default")
    assert folders.writable_folder() == user_home
    monkeypatch.setenv(folders.LEADERBOARD_ENV, str(tmp_path / "env"))
    assert folders.user_leaderboard_dir() == (tmp_path / "env", "$IVOS_BENCH_LEADERBOARD")
    assert folders.writable_folder() == tmp_path / "env"
    assert folders.writable_folder(tmp_path / "given") == tmp_path / "given"


def test_merge_the_users_entry_wins_an_id_in_both(user_home: Path) -> None:
    _user_board(user_home)
    shipped = load_entries(SHIPPED)
    board = folders.load_board()
    assert board.replaced == [BASELINE]
    assert len(board.entries) == len(shipped) + 1
    assert [e.id for e in board.entries] == sorted(e.id for e in board.entries)
    mine = {e.id: e for e in board.entries}
    assert mine[BASELINE].path == user_home / f"{BASELINE}.json"
    assert mine[BASELINE].entry.scores["scale"]["mIoU"] == 99.5
    assert mine["reported--ivos--hri--motadapt-1"].path.parent == SHIPPED
    assert folders.load_board(entries="shipped").entries == shipped
    assert [e.id for e in folders.load_board(entries="folder").entries] == [
        BASELINE, "reported--ivos--hri--mine"]


def test_missing_folders(user_home: Path, tmp_path: Path) -> None:
    # nothing added yet: the default folder may be absent, the shipped entries show
    assert folders.load_board().entries == load_entries(SHIPPED)
    with pytest.raises(Exception, match="no such leaderboard folder"):
        folders.load_board(entries="folder")
    with pytest.raises(Exception, match="no such leaderboard folder"):
        folders.load_board(tmp_path / "typo")


def test_cli_show_and_render_read_shipped_and_user_entries(
        user_home: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run_main(["leaderboard", "show", "--dataset", "ivos"], capsys)
    assert code == 0, err
    assert "MotAdapt-2" in out and "Mine" not in out
    _user_board(user_home)
    code, out, err = run_main(["leaderboard", "show", "--dataset", "ivos", "--split",
                               "scale"], capsys)
    assert code == 0, err
    assert "Mine" in out and "99.5" in out and "14.5" not in out  # shipped Baseline replaced
    assert f"replaces the shipped entries {BASELINE}" in err
    code, out, _ = run_main(["leaderboard", "show", "--entries", "shipped", "--dataset",
                             "ivos", "--split", "scale"], capsys)
    assert code == 0 and "14.5" in out and "Mine" not in out
    code, _, err = run_main(["leaderboard", "show", "--dir", str(tmp_path / "typo")], capsys)
    assert code == 2 and "no such leaderboard folder" in err and "Traceback" not in err
    code, _, err = run_main(["leaderboard", "show", "--dataset", "nope"], capsys)
    assert code == 1 and f"no entries in the shipped entries and {user_home}" in err
    code, _, err = run_main(["leaderboard", "render", "-o", str(tmp_path / "site")], capsys)
    assert code == 0, err
    assert "Mine" in (tmp_path / "site" / "index.html").read_text()


def test_rendering_the_shipped_entries_gives_the_committed_page(
        user_home: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The re-render command that docs/leaderboard.md gives, whatever the user's folder holds."""
    _user_board(user_home)
    code, _, err = run_main(["leaderboard", "render", "--entries", "shipped", "-o",
                             str(tmp_path / "out")], capsys)
    assert code == 0, err
    for name in ("leaderboard.md", "index.html"):
        assert (tmp_path / "out" / name).read_bytes() == (SHIPPED / "rendered" / name).read_bytes()


def test_add_never_writes_into_an_installed_package(tmp_path: Path, user_home: Path,
                                                    monkeypatch: pytest.MonkeyPatch,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setattr(version, "git_commit", lambda root=None: None)  # an installed wheel
    with pytest.raises(Exception, match="shipped inside the installed ivos-bench package"):
        folders.writable_folder(SHIPPED)
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    before = sorted(p.name for p in SHIPPED.iterdir())
    code, _, err = run_main(["leaderboard", "add", str(run_dir), "--dir", str(SHIPPED)], capsys)
    assert code == 1 and "installed ivos-bench package" in err and "Traceback" not in err
    assert sorted(p.name for p in SHIPPED.iterdir()) == before
    # in a checkout, the shipped folder is where maintainers add shipped entries
    monkeypatch.setattr(version, "git_commit", lambda root=None: "0" * 40)
    assert folders.writable_folder(SHIPPED) == SHIPPED


def test_the_shipped_folder_copy_is_not_special(tmp_path: Path, user_home: Path) -> None:
    copy = tmp_path / "copy"
    shutil.copytree(SHIPPED, copy)
    board = folders.load_board(copy)
    assert len(board.replaced) == len(load_entries(SHIPPED))  # identical ids all replaced
    assert all(e.path.parent == copy for e in board.entries)
