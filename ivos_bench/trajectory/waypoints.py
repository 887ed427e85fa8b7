"""Reading and validating ``waypoints.csv`` / ``trajectory.csv`` (docs/data-layout.md).

Format: a header ``time_s,a1,...,a7``, one row per way-point, ``#`` comment lines and blank
lines ignored. Rules: 7 joints, finite numbers, strictly increasing times (no duplicate
stamps), at least 2 rows, joint values within limits when given. Every violation is an
IvosError naming the file and line.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.storage import AnyPath, as_path

NUM_JOINTS = 7


@dataclass(frozen=True, eq=False)
class Waypoints:
    """Time stamps ``t`` (s, float64 (N,)), joint positions ``q`` (rad, float64 (N, 7)),
    the joint column names, and the 1-based file line of each row (for messages)."""

    t: np.ndarray
    q: np.ndarray
    joint_names: tuple[str, ...]
    lines: tuple[int, ...]
    source: str | None = None


def _number(cell: str, file: AnyPath, line: int, column: int, name: str) -> float:
    try:
        value = float(cell)
    except ValueError:
        raise IvosError(f"{name}: {cell.strip()!r} is not a number", file=file, line=line,
                        column=column) from None
    if not math.isfinite(value):
        raise IvosError(f"{name}: {cell.strip()} is not finite", file=file, line=line,
                        column=column)
    return value


def read_waypoints(path: str | AnyPath,
                   joint_limits: Sequence[Sequence[float]] | None = None,
                   *, min_rows: int = 2, limits_file: str | AnyPath | None = None,
                   data: bytes | None = None) -> Waypoints:
    """Read and validate a way-point (or recorded trajectory) CSV file.

    ``joint_limits``: 7 ``[lo, hi]`` pairs in radians (session.json ``joint_limits_rad``);
    a value outside ``[lo, hi]`` is an error; ``limits_file`` (the session.json) is named
    when the limits themselves are malformed. ``column`` in messages is 1-based. ``data``:
    the file's bytes when the caller has read them (the file is not read again).
    """
    path = as_path(path)
    try:
        text = (path.read_bytes() if data is None else data).decode("utf-8")
    except OSError as exc:
        raise InputUnreadable(f"cannot read: {exc.strerror or exc}", file=path) from exc
    except UnicodeDecodeError:
        raise InputUnreadable("not a UTF-8 text file", file=path) from None
    if joint_limits is not None and (
            len(joint_limits) != NUM_JOINTS
            or any(len(p) != 2 or not p[0] <= p[1] for p in joint_limits)):
        raise IvosError(f"joint_limits_rad must be {NUM_JOINTS} [lo, hi] pairs with lo <= hi",
                        file=limits_file)
    header: list[str] | None = None
    times: list[float] = []
    rows: list[list[float]] = []
    lines: list[int] = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        s = raw.strip()
        if not s or s.startswith("#"):
            continue
        cells = [c.strip() for c in s.split(",")]
        if header is None:
            header = cells
            if header[0] != "time_s" or len(header) != NUM_JOINTS + 1:
                raise IvosError(f"header must be time_s and {NUM_JOINTS} joint columns "
                                f"(time_s,a1,...,a7), got {s!r}", file=path, line=lineno)
            continue
        if len(cells) != NUM_JOINTS + 1:
            raise IvosError(f"expected {NUM_JOINTS + 1} values (time and {NUM_JOINTS} joints), "
                            f"got {len(cells)}", file=path, line=lineno)
        t = _number(cells[0], path, lineno, 1, "time_s")
        q = [_number(c, path, lineno, j + 2, header[j + 1]) for j, c in enumerate(cells[1:])]
        if times and t <= times[-1]:
            what = "duplicate time stamp" if t == times[-1] else "time goes backwards"
            raise IvosError(f"{what}: {t} after {times[-1]} (line {lines[-1]}); times must "
                            "be strictly increasing", file=path, line=lineno, column=1)
        if joint_limits is not None:
            for j, v in enumerate(q):
                lo, hi = joint_limits[j]
                if not lo <= v <= hi:
                    raise IvosError(f"{header[j + 1]} = {v} rad is outside the joint limits "
                                    f"[{lo}, {hi}]", file=path, line=lineno, column=j + 2)
        times.append(t)
        rows.append(q)
        lines.append(lineno)
    if header is None:
        raise IvosError("empty: no header time_s,a1,...,a7", file=path)
    if len(times) < min_rows:
        raise IvosError(f"needs at least {min_rows} rows, has {len(times)}", file=path)
    return Waypoints(t=np.asarray(times, dtype=np.float64),
                     q=np.asarray(rows, dtype=np.float64).reshape(len(rows), NUM_JOINTS),
                     joint_names=tuple(header[1:]), lines=tuple(lines), source=str(path))
