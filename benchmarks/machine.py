"""What the benchmarks print about the machine they ran on."""

from __future__ import annotations

import platform
from pathlib import Path


def cpu_model() -> str:
    """The CPU's model name (/proc/cpuinfo on Linux, else what ``platform`` knows)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def emit(text: str, write: Path | None = None) -> None:
    """Print a result table (markdown) and, with ``write``, save it there too."""
    import sys

    sys.stdout.write(text + "\n")
    if write is not None:
        write.write_text(text + "\n")
