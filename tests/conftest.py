"""Test helpers shared across folders (``tests/digests.py``, ``tests/cli_main.py``) are
importable from every test module, whichever subset of the suite runs; every test ends
with :mod:`ivos_bench.storage` unconfigured (an in-process ``--storage-option`` or
``--storage-cache`` would otherwise reach the next test)."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))


@pytest.fixture(autouse=True)
def storage_settings() -> Iterator[None]:
    """No storage options and no local cache once the test ends, whatever it configured."""
    from ivos_bench import storage

    yield
    storage.configure({}, cache_dir="")
