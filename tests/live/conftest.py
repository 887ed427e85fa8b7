"""Fixtures of the live tests; the clip maker lives in clip.py (importable by name)."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
