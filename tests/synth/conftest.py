"""Tiny synthetic worlds, generated once per test session."""

from __future__ import annotations

from pathlib import Path

import pytest

from ivos_bench.synth import generate


@pytest.fixture(scope="session")
def tiny_worlds(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    base = tmp_path_factory.mktemp("synth")
    out = {}
    for layout in ("raw", "release", "davis"):
        generate(base / layout, "tiny", 0, layout, progress=False)
        out[layout] = base / layout
    return out
