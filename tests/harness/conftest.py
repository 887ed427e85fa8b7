"""Fixtures: tiny real indexes (IVOS release and DAVIS layouts) built once per session."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from harness_data import davis_dataset, release_dataset


@pytest.fixture(scope="session")
def release_index(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from ivos_bench.index.build import build_index

    base = tmp_path_factory.mktemp("release")
    release_dataset(base / "data")
    build_index(base / "data", base / "index", progress=False)
    return base / "index"


@pytest.fixture(scope="session")
def davis_index(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from ivos_bench.index.build import build_index

    base = tmp_path_factory.mktemp("davis")
    davis_dataset(base / "data")
    build_index(base / "data", base / "index", progress=False)
    return base / "index"
