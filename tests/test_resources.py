"""The shipped data is read from inside the package (importlib.resources) for any install
kind, a zipped one included; the platform's user folders are where the docs say."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import ivos_bench
from ivos_bench import resources
from ivos_bench.errors import IvosError

PACKAGE = Path(ivos_bench.__file__).resolve().parent


def test_shipped_folders_live_inside_the_package() -> None:
    splits, board = resources.data_dir("splits"), resources.data_dir("leaderboard")
    assert splits == PACKAGE / "data" / "splits"
    assert (splits / "ivos-v1.json").is_file() and (splits / "protocols-v1.json").is_file()
    assert any(board.glob("reported--ivos--hri--*.json")) and (board / "schema.json").is_file()
    with pytest.raises(ValueError, match="unknown data folder"):
        resources.data_dir("weights")


def test_a_package_without_its_data_is_a_clear_error(tmp_path: Path,
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(resources, "files", lambda _package: tmp_path)
    with pytest.raises(IvosError, match="data folder splits/ is missing from the installed"):
        resources.data_dir("splits")


def test_zipped_install_reads_the_data_through_a_cached_extraction(tmp_path: Path) -> None:
    archive = tmp_path / "ivos_bench.zip"
    with zipfile.ZipFile(archive, "w") as zf:
        for path in sorted(PACKAGE.rglob("*")):
            if path.is_file() and "__pycache__" not in path.parts:
                zf.write(path, Path("ivos_bench") / path.relative_to(PACKAGE))
    code = ("import sys; sys.path.insert(0, sys.argv[1])\n"
            "import ivos_bench, ivos_bench.resources as r\n"
            "from ivos_bench.index.splits import load_split_file\n"
            "assert ivos_bench.__file__.startswith(sys.argv[1]), ivos_bench.__file__\n"
            "d = r.data_dir('splits')\n"
            "assert load_split_file(d / 'ivos-v1.json').name == 'ivos-v1'\n"
            "assert r.data_dir('splits') == d\n"
            "print(d); print(r.data_dir('leaderboard'))\n")
    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path / "cache"), "PYTHONPATH": ""}
    out = subprocess.run([sys.executable, "-c", code, str(archive)], env=env, cwd=tmp_path,
                         capture_output=True, text=True, check=False)
    assert out.returncode == 0, out.stderr
    splits, board = (Path(line) for line in out.stdout.split())
    cache = tmp_path / "cache" / "ivos-bench" / "package-data"
    assert splits.parent.parent == cache and splits.name == "splits"
    shipped = PACKAGE / "data"
    for name, folder in (("splits", splits), ("leaderboard", board)):
        want = sorted(p.relative_to(shipped / name) for p in (shipped / name).rglob("*")
                      if p.is_file())
        assert sorted(p.relative_to(folder) for p in folder.rglob("*") if p.is_file()) == want
        assert all((folder / p).read_bytes() == (shipped / name / p).read_bytes()
                   for p in want)


def test_user_folders_follow_the_platform(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(Path, "home", classmethod(lambda cls: tmp_path / "home"))
    home = tmp_path / "home"
    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.delenv("XDG_DATA_HOME", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/ignored")
    assert resources.user_data_dir() == home / ".local" / "share" / "ivos-bench"
    assert resources.user_cache_dir() == home / ".cache" / "ivos-bench"
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "xdg"))
    assert resources.user_data_dir() == tmp_path / "xdg" / "ivos-bench"
    monkeypatch.setattr(sys, "platform", "darwin")
    assert resources.user_data_dir() == home / "Library" / "Application Support" / "ivos-bench"
    assert resources.user_cache_dir() == home / "Library" / "Caches" / "ivos-bench"
    monkeypatch.setattr(sys, "platform", "win32")
    monkeypatch.setenv("LOCALAPPDATA", str(tmp_path / "local"))
    assert resources.user_data_dir() == tmp_path / "local" / "ivos-bench"
    assert resources.user_cache_dir() == tmp_path / "local" / "ivos-bench" / "Cache"


def test_info_paths_names_where_each_thing_is_read(tmp_path: Path,
                                                   monkeypatch: pytest.MonkeyPatch,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    from cli_main import run_main

    from ivos_bench.version import git_commit

    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.setenv("IVOS_BENCH_LEADERBOARD", str(tmp_path / "mine"))
    monkeypatch.delenv("IVOS_BENCH_CACHE", raising=False)
    code, out, err = run_main(["info", "--paths", "--json"], capsys)
    assert code == 0, err
    got = json.loads(out)
    assert got["version"]["path"] == ivos_bench.__version__
    assert got["commit"]["path"] == git_commit()
    assert got["package"]["path"] == str(PACKAGE)
    assert got["shipped splits"] == {"path": str(PACKAGE / "data" / "splits"),
                                     "source": "package data", "exists": True}
    assert got["user leaderboard"] == {"path": str(tmp_path / "mine"),
                                       "source": "$IVOS_BENCH_LEADERBOARD", "exists": False}
    assert got["cache"]["path"] == str(tmp_path / "cache" / "ivos-bench")
    code, out, _ = run_main(["info", "--paths"], capsys)
    assert code == 0
    assert f"user leaderboard     {tmp_path / 'mine'}  ($IVOS_BENCH_LEADERBOARD, not created" in out
    assert "shipped leaderboard" in out
    assert run_main(["info", "--paths", str(tmp_path)], capsys)[0] == 2
    code, _, err = run_main(["info"], capsys)
    assert code == 2 and "Missing argument 'INDEX' (or give --paths)" in err
