"""Shared click options: the selection language (docs/protocols.md) for every verb, and
the storage options of verbs whose paths may be URIs (:func:`storage_options`).

Usage::

    @click.command()
    @selection_options
    def verb(**kwargs):
        selection = selection_from_kwargs(kwargs)   # pops the selection keys

Every key is repeatable and takes comma-separated values too
(``--split scale --split rotation`` == ``--split scale,rotation``): OR within a key,
AND across keys.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import click

from ivos_bench.errors import IvosError
from ivos_bench.index.selection import KEYS, Selection

F = TypeVar("F", bound=Callable[..., Any])

_HELP = {
    "split": "Split name (e.g. scale, tasks, val) or SET:SPLIT (davis-2016:val).",
    "setting": "teaching, task or video.",
    "transformation": ("translation, scale, planar_rotation, out_of_plane_rotation, non_rigid,"
                       " rotation."),
    "illumination": "daylight or indoor.",
    "category": "Object category (bottle, mug, ...).",
    "instance": "Object instance (bottle2, ...).",
    "task": "Manipulation task (cutting, pouring, stirring, drinking).",
    "actor": "human or robot.",
    "sequence": "Sequence id; a value ending in / selects every id under it.",
}


def selection_options(func: F) -> F:
    """Add ``--split --setting ... --sequence`` and ``--splits-file`` to a click command."""
    func = click.option("--splits-file", "splits_files", multiple=True,
                        type=click.Path(exists=True, dir_okay=True),
                        help="Extra split definition file, or a folder of them (repeatable).")(func)
    for key in reversed(KEYS):
        func = click.option(f"--{key}", f"sel_{key}", multiple=True, metavar="VALUE",
                            help=_HELP[key] + " Repeatable.")(func)
    return func


def _set_storage_options(ctx: click.Context, param: click.Parameter,
                         values: tuple[str, ...]) -> None:
    from ivos_bench.storage import configure, parse_storage_option

    try:
        configure(dict(parse_storage_option(v) for v in values))
    except IvosError as exc:
        raise click.BadParameter(exc.message, ctx=ctx, param=param) from None


def _set_storage_cache(ctx: click.Context, param: click.Parameter, value: str | None) -> None:
    if value is not None:
        from ivos_bench.storage import configure

        configure(cache_dir=value)


class FolderOrUri(click.ParamType):
    """A folder argument that may also be a URI (``s3://bucket/ivos.index``): a URI is
    passed on as it is (the command opens it and names it in its errors), a local path is
    checked as ``click.Path(file_okay=False, exists=exists)`` checks it."""

    name = "folder"

    def __init__(self, exists: bool = False) -> None:
        self._path = click.Path(exists=exists, file_okay=False)

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None
                ) -> str:
        from ivos_bench.storage import is_uri

        if is_uri(value):
            return str(value)
        return str(self._path.convert(value, param, ctx))


def storage_options(func: F) -> F:
    """Add ``--storage-option KEY=VALUE`` (repeatable) and ``--storage-cache DIR`` to a
    command whose paths may be URIs (``s3://``, ``gs://``, ``az://``, ``memory://``;
    docs/distributed.md). They configure :mod:`ivos_bench.storage` for the command and
    take no argument of their own."""
    func = click.option("--storage-cache", type=click.Path(file_okay=False), default=None,
                        expose_value=False, callback=_set_storage_cache, metavar="DIR",
                        help="Keep a local copy of each file read from a store in DIR "
                        "(read once, reused by later commands).")(func)
    func = click.option("--storage-option", multiple=True, metavar="KEY=VALUE",
                        expose_value=False, callback=_set_storage_options,
                        help="Keyword of the store's fsspec filesystem for every URI of "
                        "the command, e.g. endpoint_url=http://localhost:9000 or anon=true "
                        "(repeatable; JSON values are parsed). Credentials: prefer the "
                        "environment or the store's own config files.")(func)
    return func


def selection_from_kwargs(kwargs: dict[str, Any]) -> Selection:
    """Pop the options :func:`selection_options` added out of ``kwargs``; return the Selection."""
    values: dict[str, tuple[str, ...]] = {}
    for key in KEYS:
        raw = kwargs.pop(f"sel_{key}", ()) or ()
        items = [v.strip() for chunk in raw for v in str(chunk).split(",") if v.strip()]
        values[key] = tuple(dict.fromkeys(items))
    files = tuple(str(p) for p in (kwargs.pop("splits_files", ()) or ()))
    return Selection(**values, splits_files=files)


class PathOrURI(click.ParamType):
    """A local path, checked like ``click.Path`` (``exists``, ``file_okay``, ``dir_okay``:
    a missing local path is click's clear usage error), or a URI (``s3://``, ``gs://``,
    ``memory://`` ...), passed on as the string: the store is opened and checked by the
    command, after ``--storage-option`` has configured it. ``file://`` URIs are local
    paths. Local values convert to :class:`pathlib.Path` (URIs stay ``str``)."""

    name = "path"

    def __init__(self, *, exists: bool = False, file_okay: bool = True,
                 dir_okay: bool = True) -> None:
        self._local = click.Path(exists=exists, file_okay=file_okay, dir_okay=dir_okay,
                                 path_type=Path)

    def convert(self, value: Any, param: click.Parameter | None,
                ctx: click.Context | None) -> Any:
        from ivos_bench.storage import as_path, is_uri

        if isinstance(value, str) and is_uri(value):
            if value.lower().startswith(("file://", "local://")):
                return self._local.convert(str(as_path(value)), param, ctx)
            return value
        return self._local.convert(value, param, ctx)
