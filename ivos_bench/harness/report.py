"""How a run reports its progress: a tqdm bar of frames (units in its description) on a
terminal, one line per finished unit otherwise.

The unit lines are progress, not warnings: without a ``log`` callback they go to the
``ivos_bench.harness.report`` logger at INFO (shown by the CLI; in a notebook or on a Dask
worker once logging is configured at INFO, e.g. ``logging.basicConfig(level="INFO")``)."""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

from ivos_bench.harness.worker import UnitResult
from ivos_bench.progress import progress_bar, show_progress

_log = logging.getLogger(__name__)


class RunProgress:
    """``enabled``: None = a bar when stderr is a terminal, unit lines otherwise; False =
    neither (unless ``log`` is given); True = a bar. ``log`` receives the unit lines
    (default: this module's logger, at INFO)."""

    def __init__(self, total_frames: int, total_units: int, enabled: bool | None,
                 log: Callable[[str], None] | None) -> None:
        self.units_total = total_units
        self.units_done = 0
        tty = show_progress(enabled)
        self.log = log if log is not None else (None if tty or enabled is False else
                                                _log.info)
        self.bar: Any = None
        if tty:
            self.bar = progress_bar(total=total_frames, unit="frame", dynamic_ncols=True,
                                    desc=f"units 0/{total_units}", show=True)

    def frames(self, n: int) -> None:
        """``n`` more frames scored (live progress of in-process units)."""
        if self.bar is not None:
            self.bar.update(n)

    def unit(self, uid: str, result: UnitResult, counted_frames: bool) -> None:
        """Unit ``uid`` finished; ``counted_frames``: its frames were reported live."""
        self.units_done += 1
        if self.bar is not None:
            if not counted_frames:
                self.bar.update(result.frames)
            self.bar.set_description(f"units {self.units_done}/{self.units_total}")
        if self.log is not None:
            what = "done" if result.status == "done" else f"FAILED: {result.error['message']}" \
                if result.error else "FAILED"
            self.log(f"[{self.units_done}/{self.units_total}] {uid}: {what} "
                     f"({result.frames} frames, {result.timings.get('wall_s', 0.0):.2f} s)")

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
