"""Executors: where units run. All yield :class:`UnitResult` objects as units finish;
the local ones also call ``on_part`` with each :class:`SequencePart` (an evaluated
sequence a unit has finished) as it comes, in the client's thread and before that unit's
result, so that an interrupted run keeps the sequences it finished (``--resume`` segments
only the rest). Dask returns whole units (docs/runs.md).

- ``InProcessExecutor``: in this process, one unit after the other (``--workers 1``);
- ``ProcessExecutor``: a local pool of ``workers`` spawned processes;
- ``DaskExecutor``: tasks on a Dask distributed cluster (``address``), or on a
  ``LocalCluster`` of ``workers`` single-threaded processes started for the run.

Workers open the index at ``UnitTask.index_path`` themselves; a unit's result does not
depend on where it runs.
"""

from __future__ import annotations

import concurrent.futures as cf
import logging
import multiprocessing
import uuid
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from ivos_bench.errors import IvosError
from ivos_bench.harness.worker import SequencePart, UnitResult, UnitTask, execute_unit
from ivos_bench.parallel import process_pool
from ivos_bench.vocab import EXECUTORS

#: Seconds to wait for a Dask scheduler at ``--address``.
CONNECT_TIMEOUT_S = 20.0
#: Seconds between looks at the parts queue while local worker processes run.
_POLL_S = 0.05

#: Receives the finished sequences of running units.
PartSink = Callable[[SequencePart], None]


class InProcessExecutor:
    """Run units here, in order; ``idx`` is the index already open in this process."""

    def __init__(self, idx: Any = None) -> None:
        self.idx = idx

    def run(self, tasks: Sequence[UnitTask], on_frame: Callable[[int], None] | None = None,
            on_part: PartSink | None = None) -> Iterator[UnitResult]:
        for task in tasks:
            yield execute_unit(task, self.idx, on_frame, on_part)

    def close(self) -> None:
        pass


#: Modules a forkserver imports once, so that each worker starts without re-importing them.
_PRELOAD = ["ivos_bench.harness.worker", "ivos_bench.index.api", "ivos_bench.evaluate",
            "ivos_bench.masks", "cv2", "pandas", "pyarrow.parquet"]


def _mp_context() -> multiprocessing.context.BaseContext:
    """``forkserver`` where available (no fork of a threaded client, imports done once),
    else ``spawn``."""
    if "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(_PRELOAD)
        return ctx
    return multiprocessing.get_context("spawn")


def _execute_sending_parts(task: UnitTask, parts: Any) -> UnitResult:
    """:func:`execute_unit` in a worker process, each finished sequence put on ``parts``
    (a manager queue) before the unit's result returns."""
    return execute_unit(task, on_part=parts.put)


class ProcessExecutor:
    """A pool of ``workers`` local processes (forkserver/spawn: safe with torch and
    threads); finished sequences come back through a manager queue as they finish."""

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self._pool: cf.ProcessPoolExecutor | None = None
        self._manager: Any = None

    def run(self, tasks: Sequence[UnitTask], on_frame: Callable[[int], None] | None = None,
            on_part: PartSink | None = None) -> Iterator[UnitResult]:
        if not tasks:
            return
        ctx = _mp_context()
        self._pool = process_pool(min(self.workers, len(tasks)), ctx)
        parts: Any = None
        if on_part is None:  # whole units only
            pending = {self._pool.submit(execute_unit, task) for task in tasks}
        else:
            self._manager = ctx.Manager()
            parts = self._manager.Queue()
            pending = {self._pool.submit(_execute_sending_parts, task, parts) for task in tasks}
        while pending:
            done, pending = cf.wait(pending, timeout=_POLL_S,
                                    return_when=cf.FIRST_COMPLETED)
            # a unit puts its parts before it returns: hand them over before its result
            if on_part is not None:
                for part in _drain(parts):
                    on_part(part)
            for future in done:
                yield future.result()

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        if self._manager is not None:
            self._manager.shutdown()
            self._manager = None


def _drain(parts: Any) -> Iterator[SequencePart]:
    import queue

    while True:
        try:
            yield parts.get_nowait()
        except queue.Empty:
            return


class DaskExecutor:
    """Units as tasks on Dask distributed (the ``distributed`` extra).

    With ``address`` the cluster must exist (``tcp://host:8786``); without it a
    ``LocalCluster`` of ``workers`` processes with one thread each is started and stopped.
    """

    def __init__(self, address: str | None, workers: int) -> None:
        try:
            from distributed import Client, LocalCluster
        except ImportError as exc:
            raise IvosError("--executor dask needs the 'distributed' package: "
                            "pip install 'ivos-bench[distributed]'") from exc
        self._cluster: Any = None
        try:
            if address:
                self.client = Client(address, timeout=f"{CONNECT_TIMEOUT_S}s")
            else:
                self._cluster = LocalCluster(n_workers=max(1, workers), threads_per_worker=1,
                                             processes=True, dashboard_address=None,
                                             silence_logs=logging.ERROR)
                self.client = Client(self._cluster)
        except OSError as exc:
            raise IvosError(f"cannot connect to the Dask scheduler at {address}: {exc}") from exc

    def run(self, tasks: Sequence[UnitTask], on_frame: Callable[[int], None] | None = None,
            on_part: PartSink | None = None) -> Iterator[UnitResult]:
        from distributed import as_completed

        token = uuid.uuid4().hex[:8]
        futures = [self.client.submit(execute_unit, task, key=f"ivos-unit-{token}-{task.ordinal}",
                                      pure=False) for task in tasks]
        try:
            for future in as_completed(futures):
                yield future.result()
        finally:
            for future in futures:
                future.cancel()

    def close(self) -> None:
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()


def make_executor(kind: str, workers: int = 1, address: str | None = None,
                  idx: Any = None) -> InProcessExecutor | ProcessExecutor | DaskExecutor:
    """The executor for ``--executor kind --workers N [--address URL]``."""
    if kind not in EXECUTORS:
        raise IvosError(f"unknown executor {kind!r}; known: {', '.join(EXECUTORS)}")
    if workers < 1:
        raise IvosError(f"--workers must be at least 1, got {workers}")
    if kind == "dask":
        return DaskExecutor(address, workers)
    if address:
        raise IvosError("--address is for --executor dask")
    return InProcessExecutor(idx) if workers == 1 else ProcessExecutor(workers)
