"""The shipped data folders are found in a checkout and in a wheel install."""

from __future__ import annotations

import sysconfig
from pathlib import Path

import pytest

from ivos_bench import resources
from ivos_bench.errors import IvosError


def test_checkout_folders_are_found_and_hold_the_shipped_files() -> None:
    assert (resources.data_dir("splits") / "ivos-v1.json").is_file()
    assert any(resources.data_dir("leaderboard").glob("reported--ivos--hri--*.json"))


def test_wheel_install_location_is_used_without_a_checkout(tmp_path: Path,
                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    installed = tmp_path / "prefix" / "share" / "ivos-bench" / "splits"
    installed.mkdir(parents=True)
    monkeypatch.setattr(resources, "CHECKOUT_ROOT", tmp_path / "site-packages")
    monkeypatch.setattr(sysconfig, "get_paths", lambda: {"data": str(tmp_path / "prefix")})
    assert resources.data_dir("splits") == installed
    with pytest.raises(IvosError, match="leaderboard/ folder is missing"):
        resources.data_dir("leaderboard")
