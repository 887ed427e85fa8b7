"""Ordered maps over worker processes, for the per-file work of ``index`` and ``validate``.

:func:`process_map` yields ``fn(job)`` for each job in order, in ``workers`` processes
started by a forkserver that has imported ``preload`` once (so each worker starts with
the heavy modules loaded) or, with one worker, in this process as the caller consumes.
Results are lazy: the caller's work on one result overlaps the computing of the next.
The results and their order do not depend on ``workers``; an exception of ``fn`` reaches
the caller as it was raised (pickled back). Workers run with the caller's environment as
it is when the pool starts (:func:`process_pool`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import TYPE_CHECKING, TypeVar

if TYPE_CHECKING:
    from concurrent.futures import ProcessPoolExecutor
    from multiprocessing.context import BaseContext

J = TypeVar("J")
R = TypeVar("R")


def start_forkserver(preload: Sequence[str] = ()) -> None:
    """Start the forkserver (importing ``preload`` in it) now, in the background, so that
    its start overlaps the caller's own work before the first :func:`process_map`; a
    no-op where there is no forkserver or it already runs."""
    import multiprocessing

    if "forkserver" not in multiprocessing.get_all_start_methods():
        return
    from multiprocessing import forkserver

    multiprocessing.get_context("forkserver").set_forkserver_preload(list(preload))
    forkserver.ensure_running()


def _adopt_environment(env: dict[str, str]) -> None:
    """Make ``env`` this process's environment (a pool worker's first step)."""
    import os

    os.environ.clear()
    os.environ.update(env)


def process_pool(workers: int, context: BaseContext) -> ProcessPoolExecutor:
    """A pool of ``workers`` processes of ``context`` whose workers take this process's
    environment as it is now, as spawned ones would inherit it: a forkserver's children
    otherwise have the environment of the moment the forkserver started (e.g. by an
    ``index`` earlier in this process)."""
    import os
    from concurrent.futures import ProcessPoolExecutor

    return ProcessPoolExecutor(max_workers=workers, mp_context=context,
                               initializer=_adopt_environment, initargs=(dict(os.environ),))


@contextmanager
def process_map(fn: Callable[[J], R], jobs: Sequence[J], workers: int,
                preload: Sequence[str] = ()) -> Iterator[Iterator[R]]:
    """An iterator of ``fn(job)`` per job, in order (see the module docstring). ``fn``
    must be a module-level function; the pool is shut down when the context ends."""
    if workers <= 1 or len(jobs) < 2:
        yield map(fn, jobs)
        return
    import multiprocessing

    start_forkserver(preload)
    ctx = multiprocessing.get_context("forkserver")
    chunk = max(1, min(8, len(jobs) // (4 * workers)))
    with process_pool(min(workers, len(jobs)), ctx) as pool:
        yield pool.map(fn, jobs, chunksize=chunk)
