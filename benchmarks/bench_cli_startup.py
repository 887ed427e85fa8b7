"""How long `ivos-bench --help` takes, against a bare interpreter start in the same run.

Run: .venv/bin/python benchmarks/bench_cli_startup.py [--repeat N]
The target (issue 2) is under 0.5 s on the 2-core CI machine.
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path


def _time(cmd: list[str], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeat", type=int, default=15)
    args = parser.parse_args()
    exe = shutil.which("ivos-bench", path=str(Path(sys.executable).parent)) or "ivos-bench"
    bare = _time([sys.executable, "-c", "pass"], args.repeat)
    help_ = _time([exe, "--help"], args.repeat)
    version = _time([exe, "--version"], args.repeat)
    print("| command | median wall time | vs bare python |")
    print("|---|---|---|")
    print(f"| python -c pass | {bare * 1000:.0f} ms | 1.0x |")
    print(f"| ivos-bench --help | {help_ * 1000:.0f} ms | {help_ / bare:.1f}x |")
    print(f"| ivos-bench --version | {version * 1000:.0f} ms | {version / bare:.1f}x |")
    if help_ >= 0.5:
        sys.exit(f"ivos-bench --help took {help_:.3f} s (target < 0.5 s)")


if __name__ == "__main__":
    main()
