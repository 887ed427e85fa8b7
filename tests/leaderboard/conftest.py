from __future__ import annotations

import sys
from pathlib import Path

TESTS = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(TESTS / "submission"))
sys.path.insert(0, str(TESTS))  # cli_main
