"""Fixtures of the viewer tests; helpers live in viz_fixtures.py (a unique module name, so
that no test imports another folder's conftest by mistake)."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from viz_fixtures import world

__all__ = ["world"]
