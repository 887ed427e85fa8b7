"""Progress bars: a tqdm bar on stderr when stderr is a terminal (or when asked for).

A leaf (stdlib only; tqdm is imported when a bar is made). A hidden bar is a disabled
tqdm: it passes its items through and ignores ``update``, so callers need no branches.
"""

from __future__ import annotations

import sys
from collections.abc import Iterable
from typing import TYPE_CHECKING, Any, TypeVar, overload

if TYPE_CHECKING:
    from tqdm import tqdm

T = TypeVar("T")


def show_progress(show: bool | None = None) -> bool:
    """Whether to show a bar: ``show`` when given, else whether stderr is a terminal."""
    return sys.stderr.isatty() if show is None else show


@overload
def progress_bar(items: Iterable[T], *, desc: str | None = ..., unit: str = ...,
                 show: bool | None = ..., leave: bool = ..., total: int | None = ...,
                 initial: int = ..., dynamic_ncols: bool = ...) -> tqdm[T]: ...


@overload
def progress_bar(items: None = ..., *, desc: str | None = ..., unit: str = ...,
                 show: bool | None = ..., leave: bool = ..., total: int,
                 initial: int = ..., dynamic_ncols: bool = ...) -> tqdm[Any]: ...


def progress_bar(items: Iterable[Any] | None = None, *, desc: str | None = None,
                 unit: str = "it", show: bool | None = None, leave: bool = True,
                 total: int | None = None, initial: int = 0,
                 dynamic_ncols: bool = False) -> tqdm[Any]:
    """A tqdm bar on stderr over ``items`` (or counting to ``total`` with ``update``),
    hidden unless :func:`show_progress` of ``show``. ``leave``: keep the finished bar on
    screen; the other arguments are tqdm's."""
    from tqdm import tqdm

    return tqdm(items, desc=desc, total=total, unit=unit, file=sys.stderr, leave=leave,
                initial=initial, dynamic_ncols=dynamic_ncols, disable=not show_progress(show))
