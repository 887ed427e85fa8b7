"""Test helpers shared across folders (``tests/digests.py``, ``tests/cli_main.py``) are
importable from every test module, whichever subset of the suite runs."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
