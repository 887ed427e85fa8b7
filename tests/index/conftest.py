from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parents[1] / "layouts"))

from ivos_layout_builders import make_davis, make_raw, make_release

from ivos_bench.index.api import Index, open_index
from ivos_bench.index.build import build_index


@pytest.fixture(scope="module")
def raw_index(tmp_path_factory: pytest.TempPathFactory) -> Index:
    d = tmp_path_factory.mktemp("raw")
    build_index(make_raw(d / "ds"), d / "idx")
    return open_index(d / "idx")


@pytest.fixture(scope="module")
def release_index(tmp_path_factory: pytest.TempPathFactory) -> Index:
    d = tmp_path_factory.mktemp("release")
    build_index(make_release(d / "ds"), d / "idx")
    return open_index(d / "idx")


@pytest.fixture(scope="module")
def davis_index(tmp_path_factory: pytest.TempPathFactory) -> Index:
    d = tmp_path_factory.mktemp("davis")
    build_index(make_davis(d / "ds"), d / "idx")
    return open_index(d / "idx")
