"""Where a dataset, an index or a run folder lives: a local path or an fsspec URI.

:func:`as_path` turns what a user typed into a :class:`pathlib.Path` (plain paths and
``file://``) or a :class:`StorePath` (``s3://``, ``gs://``, ``az://``, ``memory://``, any
protocol fsspec knows, chained ones such as ``simplecache::s3://`` included). A
StorePath has the part of pathlib's API the project uses (``/``, ``name``, ``parent``,
``is_dir``, ``iterdir``, ``read_bytes``, ``stat`` ...), so the layouts, the index and the
harness read either kind through one code path. ``AnyPath`` is their union.

Contracts:

- Reads go per file, as needed (``read_range`` for headers); nothing downloads a folder.
- :meth:`StorePath.listed` takes one recursive listing of a folder, and every ``is_dir`` /
  ``iterdir`` / ``stat`` below it is answered from it (one paginated LIST on S3 instead of
  one per folder).
- Writes are one object each (:func:`write_bytes`): an object store shows an object
  whole or not at all, which is the store's form of write-then-rename. Folders of several
  files (an index, a run folder) are written with their commit file last (docs/distributed.md).
- Credentials come from the standard places (the environment, each store's own config
  files, fsspec's config) and from :func:`configure` (the CLI's ``--storage-option``).
  ``str()`` of a StorePath is its URI alone: options never enter a path, a log line, the
  index or run.json.

fsspec (and a protocol's package, e.g. s3fs) is imported only when a URI is used.
"""

from __future__ import annotations

import contextlib
import fnmatch
import io
import json
import os
import posixpath
import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
from typing import IO, Any, Protocol, Union

from ivos_bench.errors import InputUnreadable, IvosError

#: ``proto://`` or a chain ``a::b://`` at the start of a string (one letter + ``:`` is a
#: Windows drive, not a scheme: a scheme here has at least two characters)
_SCHEME = re.compile(r"^([A-Za-z][A-Za-z0-9+.\-]+)(::|://)")
#: protocols whose files live in this process only: other processes cannot open them
_PROCESS_LOCAL = frozenset({"memory"})
#: the extra that brings a protocol's package (the hint of a missing-package error)
_EXTRAS = {"s3": "s3", "s3a": "s3", "gs": "gcs", "gcs": "gcs", "az": "azure", "abfs": "azure",
           "abfss": "azure", "adl": "azure"}

class StoreError(InputUnreadable, OSError):
    """A store could not be reached or refused a request (no credentials, access denied,
    no connection): located at the URI, readable by every ``except OSError`` too."""


def _store_failure(path: StorePath, exc: BaseException) -> BaseException:
    """What a failed store call raises: a missing file stays FileNotFoundError (callers
    say "no such file"); OS errors and the store client's own errors become StoreError
    naming the URI."""
    if isinstance(exc, (FileNotFoundError, IsADirectoryError, NotADirectoryError, StoreError,
                        IvosError)):
        return exc
    reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
    hint = ""
    if isinstance(exc, PermissionError) or "credential" in reason.lower():
        hint = (" (credentials come from the environment, the store's config files or "
                "--storage-option)")
    return StoreError(f"store request failed: {type(exc).__name__}: {reason}{hint}",
                      file=str(path))


def _guarded(method: Any) -> Any:
    """Run a StorePath method with the store's failures turned into :class:`StoreError`."""
    import functools

    @functools.wraps(method)
    def call(self: StorePath, *args: Any, **kwargs: Any) -> Any:
        try:
            return method(self, *args, **kwargs)
        except Exception as exc:
            failure = _store_failure(self, exc)
            if failure is exc:
                raise
            raise failure from exc

    return call


_options: dict[str, Any] = {}
_cache_dir: str | None = None


def configure(options: Mapping[str, Any] | None = None, cache_dir: str | Path | None = None
              ) -> None:
    """Set the storage options every URI of this process is opened with (``--storage-option``:
    keyword arguments of the protocol's fsspec filesystem, e.g. ``endpoint_url`` or
    ``anon`` for s3fs) and an optional local cache folder for the files read (fsspec's
    ``filecache``: each remote file is downloaded once, on first read). ``None`` leaves a
    setting as it is; an empty mapping clears the options."""
    global _cache_dir
    if options is not None:
        _options.clear()
        _options.update(options)
    if cache_dir is not None:
        _cache_dir = str(cache_dir) if str(cache_dir) else None


@dataclass(frozen=True)
class StorageSettings:
    """What :func:`configure` set in one process, in the form a worker process takes
    (:func:`settings`, :func:`apply_settings`); picklable. The values may be credentials:
    the repr shows the option names only, and nothing writes it to a file."""

    options: Mapping[str, Any] = field(default_factory=dict)

    def __repr__(self) -> str:
        return f"StorageSettings(options={sorted(self.options)})"


def settings() -> StorageSettings | None:
    """This process's storage options (``--storage-option``) for its worker processes
    (forkserver children, Dask workers do not share the client's memory), or None when
    none are set (a worker then keeps its own). The local cache folder is not included:
    it belongs to this process and machine."""
    return StorageSettings(dict(_options)) if _options else None


def apply_settings(given: StorageSettings | None) -> None:
    """Make ``given`` (from :func:`settings` in the client) this process's storage options;
    None changes nothing."""
    if given is not None:
        configure(given.options)


def settings_token() -> str:
    """A short digest of the current options (in-memory cache keys: an index opened with
    other options, e.g. other credentials, is another entry). Not the options themselves."""
    import hashlib

    text = json.dumps(_options, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def parse_storage_option(text: str) -> tuple[str, Any]:
    """``key=value`` -> (key, value). The value is read as JSON when it is an object, an
    array, a number, ``true``, ``false`` or ``null`` (so ``anon=true`` is a bool and
    ``client_kwargs={"region_name": "eu-west-1"}`` a dict); anything else, or a JSON
    string such as ``key="123"``, is a string."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key.isidentifier():
        raise IvosError(f"storage option {text!r} is not KEY=VALUE (KEY a keyword of the "
                        "store's fsspec filesystem, e.g. endpoint_url=http://localhost:9000)")
    try:
        value: Any = json.loads(raw)
    except ValueError:
        value = raw
    return key, value


def is_uri(value: object) -> bool:
    """True for a string naming a protocol (``s3://b/k``, ``simplecache::s3://b/k``,
    ``file:///x``), False for a plain path."""
    return isinstance(value, str) and _SCHEME.match(value) is not None


def as_path(value: str | os.PathLike[str] | StorePath, *, cached: bool = True) -> AnyPath:
    """A local :class:`~pathlib.Path` for a plain path or ``file://`` URI, else a
    :class:`StorePath` on the URI's filesystem (with the :func:`configure` options).
    ``cached=False`` bypasses the configured local cache folder: for a folder whose files
    change (a run folder), which the cache would answer with the copy it read first."""
    if isinstance(value, (StorePath, Path)):
        return value
    text = os.fspath(value)
    m = _SCHEME.match(text)
    if m is None:
        return Path(text)
    if m.group(2) == "://" and m.group(1).lower() in ("file", "local"):
        return Path(text[len(m.group(0)):] or "/")
    return _store_path(text, cached)


def _store_path(uri: str, cached: bool = True) -> StorePath:
    fsspec = _import_fsspec(uri)
    prefix = uri[: uri.index("://") + 3]
    protocol = prefix[:-3].split("::")[-1].lower()
    try:
        fs, path = fsspec.core.url_to_fs(uri, **_options)
        if cached and _cache_dir is not None and "::" not in prefix:
            fs = fsspec.filesystem("filecache", fs=fs, cache_storage=_cache_dir)
    except ImportError as exc:
        extra = _EXTRAS.get(protocol)
        hint = (f"pip install 'ivos-bench[{extra}]'" if extra
                else "install the fsspec package for this protocol")
        raise IvosError(f"cannot open {uri}: {exc} ({hint})") from exc
    except (ValueError, TypeError) as exc:
        raise IvosError(f"cannot open {uri}: {exc}") from exc
    path = str(path).rstrip("/") or "/"
    return StorePath(fs, prefix, path, anchor=(uri.rstrip("/") or uri, path))


def _import_fsspec(uri: str) -> Any:
    try:
        import fsspec
        import fsspec.core
    except ImportError as exc:  # pragma: no cover - fsspec comes with the package
        raise IvosError(f"cannot open {uri}: fsspec is not installed (pip install fsspec)") \
            from exc
    return fsspec


@dataclass(frozen=True)
class StoreStat:
    """What ``stat()`` gives of a stored file: its size in bytes (``st_mtime`` 0 where the
    store does not say)."""

    st_size: int
    st_mtime: float = 0.0


class _Listing:
    """One recursive listing of a folder: every path below it with its kind and size."""

    def __init__(self, root: str, infos: Mapping[str, Mapping[str, Any]],
                 root_kind: str | None = "directory") -> None:
        self.root = root
        self.kind: dict[str, str] = {root: root_kind} if root_kind else {}
        self.size: dict[str, int] = {}
        for name, info in infos.items():
            name = name.rstrip("/")
            if name == root and info.get("type") != "directory":  # the listed path is a file
                self.kind[root] = "file"
                self.size[root] = int(info.get("size") or 0)
            if name == root or not self.covers(name):
                continue
            if info.get("type") == "directory":
                self.kind[name] = "directory"
            else:
                self.kind[name] = "file"
                self.size[name] = int(info.get("size") or 0)
            up = posixpath.dirname(name)
            while up != root and up not in self.kind:  # folders an object store only implies
                self.kind[up] = "directory"
                up = posixpath.dirname(up)
        children: dict[str, list[str]] = {}
        for name in self.kind:
            if name != root:
                children.setdefault(posixpath.dirname(name), []).append(name)
        self.children = {k: sorted(v) for k, v in children.items()}

    def covers(self, path: str) -> bool:
        return path == self.root or path.startswith(self.root.rstrip("/") + "/")


class StorePath:
    """A file or folder in an fsspec filesystem: ``fs`` the filesystem, ``path`` the
    path inside it (no protocol, no trailing slash), ``str()`` the URI. Equal, hashable
    and ordered by URI. Pickles without its listing (see :meth:`listed`)."""

    __slots__ = ("_anchor", "_listing", "fs", "path", "prefix")

    def __init__(self, fs: Any, prefix: str, path: str, listing: _Listing | None = None,
                 anchor: tuple[str, str] | None = None) -> None:
        self.fs = fs
        self.prefix = prefix  # the URI up to and including "://"
        self.path = path
        self._listing = listing
        # (URI, path) of the path this one was derived from: str() keeps the URI's own
        # spelling (a host, a bucket, a chain) and appends the relative part
        self._anchor = anchor if anchor is not None else (prefix + path.lstrip("/"), path)

    # -- pure path operations ---------------------------------------------------------
    def __str__(self) -> str:
        uri, base = self._anchor
        if self.path == base:
            return uri
        if self.path.startswith(base.rstrip("/") + "/"):
            return uri.rstrip("/") + "/" + self.path[len(base.rstrip("/")) + 1:]
        return self.prefix + self.path.lstrip("/")

    def __repr__(self) -> str:
        return f"StorePath({str(self)!r})"

    def __reduce__(self) -> tuple[Any, ...]:
        return (StorePath, (self.fs, self.prefix, self.path, None, self._anchor))

    def _key(self) -> tuple[str, str]:
        return (self.prefix, self.path)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, StorePath) and self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def __lt__(self, other: StorePath) -> bool:
        return self._key() < other._key()

    def _with_path(self, path: str) -> StorePath:
        return StorePath(self.fs, self.prefix, path, self._listing, self._anchor)

    def __truediv__(self, other: str | os.PathLike[str]) -> StorePath:
        text = os.fspath(other)
        rel = PurePosixPath(text).as_posix()
        if rel.startswith("/") or is_uri(text):
            raise ValueError(f"cannot join an absolute path to {self}: {rel}")
        joined = posixpath.normpath(posixpath.join(self.path, rel))
        return self._with_path(joined)

    def joinpath(self, *parts: str | os.PathLike[str]) -> StorePath:
        out = self
        for p in parts:
            out = out / p
        return out

    @property
    def name(self) -> str:
        return posixpath.basename(self.path)

    @property
    def suffix(self) -> str:
        return PurePosixPath(self.name).suffix

    @property
    def suffixes(self) -> list[str]:
        return PurePosixPath(self.name).suffixes

    @property
    def stem(self) -> str:
        return PurePosixPath(self.name).stem

    @property
    def parent(self) -> StorePath:
        up = posixpath.dirname(self.path)
        return self if up in ("", self.path) else self._with_path(up)

    @property
    def parts(self) -> tuple[str, ...]:
        return tuple(p for p in self.path.split("/") if p)

    def with_name(self, name: str) -> StorePath:
        return self.parent / name

    def with_suffix(self, suffix: str) -> StorePath:
        return self.parent / (self.stem + suffix)

    def relative_to(self, other: StorePath | str) -> PurePosixPath:
        base = other.path if isinstance(other, StorePath) else str(other)
        base = base.rstrip("/")
        if isinstance(other, StorePath) and other.prefix != self.prefix:
            raise ValueError(f"{self} is not in {other}")
        if self.path == base:
            return PurePosixPath(".")
        if not self.path.startswith(base + "/"):
            raise ValueError(f"{self} is not in {other}")
        return PurePosixPath(self.path[len(base) + 1:])

    def is_relative_to(self, other: StorePath | str) -> bool:
        try:
            self.relative_to(other)
        except ValueError:
            return False
        return True

    def as_posix(self) -> str:
        return str(self)

    def resolve(self) -> StorePath:
        return self

    def absolute(self) -> StorePath:
        return self

    def expanduser(self) -> StorePath:
        return self

    @property
    def process_local(self) -> bool:
        """True where only this process can open the files (``memory://``)."""
        return self.prefix.split("::")[-1][:-3].lower() in _PROCESS_LOCAL

    # -- listing ----------------------------------------------------------------------
    @_guarded
    def listed(self) -> StorePath:
        """This folder with one recursive listing of everything below it attached: paths
        derived from the result answer ``exists``/``is_dir``/``is_file``/``iterdir``/``stat``
        from it (a snapshot: files written afterwards are not seen through it)."""
        infos = self.fs.find(self.path, withdirs=True, detail=True)
        root_kind: str | None = "directory"
        if not infos or self.path in infos:  # an empty folder, a file, or nothing at all
            root_kind = ("directory" if self.fs.isdir(self.path)
                         else "file" if self.fs.isfile(self.path) else None)
        return StorePath(self.fs, self.prefix, self.path,
                         _Listing(self.path, infos, root_kind), self._anchor)

    def _listed(self) -> _Listing | None:
        ls = self._listing
        return ls if ls is not None and ls.covers(self.path) else None

    @_guarded
    def _kind(self) -> str | None:
        """``file``, ``directory`` or None (nothing there). Not fsspec's exists/isdir/
        isfile: they answer False for a store they cannot reach, which would read as "no
        such file" where the truth is "no credentials" or "no connection"."""
        ls = self._listed()
        if ls is not None:
            return ls.kind.get(self.path)
        try:
            info = self.fs.info(self.path)
        except FileNotFoundError:
            return None
        return "directory" if info.get("type") == "directory" else "file"

    def exists(self) -> bool:
        return self._kind() is not None

    def is_dir(self) -> bool:
        return self._kind() == "directory"

    def is_file(self) -> bool:
        return self._kind() == "file"

    def iterdir(self) -> Iterator[StorePath]:
        return iter([self._with_path(n) for n in self._child_names()])

    @_guarded
    def _child_names(self) -> list[str]:
        ls = self._listed()
        if ls is not None:
            if ls.kind.get(self.path) != "directory":
                raise NotADirectoryError(str(self))
            return ls.children.get(self.path, [])
        names = [(e["name"] if isinstance(e, dict) else e).rstrip("/")
                 for e in self.fs.ls(self.path, detail=True)]
        return [n for n in names if n != self.path]

    def glob(self, pattern: str) -> Iterator[StorePath]:
        """Paths below this folder matching ``pattern`` (``/``-separated; ``*``, ``?``,
        ``[...]`` within a name, ``**`` any number of folders), from one listing."""
        ls = self._listed()
        base = self if ls is not None else self.listed()
        listing = base._listing
        assert listing is not None
        want = [p for p in pattern.split("/") if p]
        prefix = self.path.rstrip("/") + "/"
        for name in sorted(listing.kind):
            if name.startswith(prefix) and _glob_match(name[len(prefix):].split("/"), want):
                yield base._with_path(name)

    @_guarded
    def stat(self) -> StoreStat:
        ls = self._listed()
        if ls is not None:
            if self.path not in ls.kind:
                raise FileNotFoundError(str(self))
            return StoreStat(ls.size.get(self.path, 0))
        info = self.fs.info(self.path)
        mtime = info.get("mtime") or info.get("LastModified") or 0.0
        return StoreStat(int(info.get("size") or 0),
                         mtime.timestamp() if hasattr(mtime, "timestamp") else float(mtime))

    # -- reading ----------------------------------------------------------------------
    @_guarded
    def read_bytes(self) -> bytes:
        data: bytes = self.fs.cat_file(self.path)
        return data

    def read_text(self, encoding: str = "utf-8", errors: str = "strict") -> str:
        return self.read_bytes().decode(encoding, errors)

    @_guarded
    def read_range(self, start: int, end: int) -> bytes:
        """Bytes ``start`` to ``end`` (exclusive; fewer at the end of the file)."""
        data: bytes = self.fs.cat_file(self.path, start=start, end=end)
        return data

    @_guarded
    def open(self, mode: str = "rb", encoding: str | None = None) -> IO[Any]:
        if "b" in mode:
            return self.fs.open(self.path, mode)
        raw = self.fs.open(self.path, mode.replace("t", "") + "b")
        return io.TextIOWrapper(raw, encoding=encoding or "utf-8")

    # -- writing (one object each) ----------------------------------------------------
    @_guarded
    def write_bytes(self, data: bytes) -> int:
        self.fs.pipe_file(self.path, bytes(data))
        return len(data)

    def write_text(self, text: str, encoding: str = "utf-8") -> int:
        return self.write_bytes(text.encode(encoding))

    @_guarded
    def mkdir(self, parents: bool = False, exist_ok: bool = False) -> None:
        """Folders exist on an object store once a file is in them; where the store has
        real folders (memory, local-like stores) they are made."""
        self.fs.makedirs(self.path, exist_ok=True)

    @_guarded
    def unlink(self, missing_ok: bool = False) -> None:
        try:
            self.fs.rm_file(self.path)
        except FileNotFoundError:
            if not missing_ok:
                raise

    @_guarded
    def remove_tree(self) -> None:
        """Delete this folder and everything below it (nothing when it is missing)."""
        if self.fs.exists(self.path):
            self.fs.rm(self.path, recursive=True)


def _glob_match(parts: list[str], pattern: list[str]) -> bool:
    """pathlib's glob on name lists: ``**`` matches zero or more names."""
    if not pattern:
        return not parts
    if pattern[0] == "**":
        return any(_glob_match(parts[i:], pattern[1:]) for i in range(len(parts) + 1))
    return bool(parts) and fnmatch.fnmatchcase(parts[0], pattern[0]) and \
        _glob_match(parts[1:], pattern[1:])


#: a local path or a path in a store
AnyPath = Union[Path, StorePath]  # noqa: UP007 (a runtime alias, Python 3.10 compatible)


def relative(path: AnyPath, root: AnyPath) -> str:
    """``path`` relative to ``root``, POSIX style; ValueError when it is not below it."""
    if isinstance(path, StorePath):
        if not isinstance(root, StorePath):
            raise ValueError(f"{path} is not in {root}")
        return path.relative_to(root).as_posix()
    if isinstance(root, StorePath):
        raise ValueError(f"{path} is not in {root}")
    return path.relative_to(root).as_posix()


def read_head(path: AnyPath, size: int) -> bytes:
    """The first ``size`` bytes of a file (fewer when it is shorter): one ranged read."""
    if isinstance(path, StorePath):
        return path.read_range(0, size)
    with open(path, "rb") as f:
        return f.read(size)


def open_binary(path: AnyPath) -> IO[bytes]:
    """A file opened for reading bytes, local or in a store (a context manager)."""
    return open(path, "rb") if isinstance(path, Path) else path.open("rb")


def local_path(path: AnyPath) -> Path | None:
    """The local path, or None for a path in a store."""
    return path if isinstance(path, Path) else None


def write_bytes(path: AnyPath, data: bytes) -> None:
    """Write a project output: atomically (temp + rename, :mod:`ivos_bench.atomic`) on a
    local disk, as one object (whole or not at all) in a store."""
    if isinstance(path, StorePath):
        path.write_bytes(data)
        return
    from ivos_bench.atomic import write_bytes as write_local

    write_local(path, data)


def write_text(path: AnyPath, text: str) -> None:
    """:func:`write_bytes` of UTF-8 text."""
    write_bytes(path, text.encode("utf-8"))


@contextlib.contextmanager
def output_dir(dest: str | AnyPath, *, force: bool = False, commit: str | None = None
               ) -> Iterator[AnyPath]:
    """A folder of outputs written as a whole; the block writes into the folder it gets.

    On a local disk this is :func:`ivos_bench.atomic.atomic_dir` (a temporary sibling,
    renamed when complete). A store has no folder rename: the block writes in place, and
    ``commit`` (relative path of the file that makes the folder valid, e.g. an index's
    ``meta/info.json``) must be written last; readers refuse the folder without it. An
    existing non-empty ``dest`` is refused unless ``force``, which removes it first; a
    failed block removes what it wrote.
    """
    dest = as_path(dest)
    if isinstance(dest, Path):
        from ivos_bench.atomic import atomic_dir

        with atomic_dir(dest, force=force) as tmp:
            yield tmp
        return
    if dest.is_file():
        raise IvosError("exists and is not a folder", file=dest)
    if dest.is_dir() and any(True for _ in dest.iterdir()):
        if not force:
            raise IvosError("exists and is not empty (use --force to replace it)", file=dest)
        if commit is not None:
            (dest / commit).unlink(missing_ok=True)  # no reader takes it from here on
        dest.remove_tree()
    try:
        yield dest
    except BaseException:
        dest.remove_tree()
        raise


def remove_tree(path: AnyPath) -> None:
    """Delete a folder and everything below it, local or in a store (nothing when it is
    missing)."""
    if isinstance(path, StorePath):
        path.remove_tree()
    else:
        import shutil

        shutil.rmtree(path, ignore_errors=True)


class StoreWriter:
    """:class:`ivos_bench.atomic.AtomicWriter`'s interface for a folder in a store:
    :meth:`write` keeps a file's data, :meth:`sync` uploads the batch, one object per file
    (concurrently where the filesystem can, as s3fs does). An object is whole or absent, so
    a reader sees the old file or the new one; as with AtomicWriter, record that the files
    are there (e.g. in run.json) only after :meth:`sync` returned."""

    def __init__(self, root: StorePath) -> None:
        self.root = root
        self._staged: dict[str, bytes] = {}

    def write(self, rel: str | os.PathLike[str], data: bytes) -> StorePath:
        """Stage ``data`` for ``root / rel`` (uploaded by :meth:`sync`); returns that path.
        Staging a path again replaces its data."""
        path = self.root / rel
        self._staged[path.path] = bytes(data)
        return path

    def sync(self) -> None:
        """Upload the staged files. On an error the batch is dropped (files uploaded before
        it stay, as AtomicWriter's renamed files do)."""
        staged, self._staged = self._staged, {}
        if len(staged) == 1:
            ((path, data),) = staged.items()
            self.root.fs.pipe_file(path, data)
        elif staged:
            self.root.fs.pipe(staged)


class BatchWriter(Protocol):
    """Writes files below a folder in batches: ``write(rel, data)`` stages, ``sync()``
    publishes."""

    def write(self, rel: str, data: bytes) -> Any: ...

    def sync(self) -> None: ...


def batch_writer(root: AnyPath) -> BatchWriter:
    """The writer of many files below ``root`` published in batches (``write`` then
    ``sync``): :class:`ivos_bench.atomic.AtomicWriter` on a local disk, :class:`StoreWriter`
    in a store."""
    if isinstance(root, StorePath):
        return StoreWriter(root)
    from ivos_bench.atomic import AtomicWriter

    return AtomicWriter(root)


def arrow_filesystem(path: AnyPath) -> tuple[Any, str]:
    """(pyarrow filesystem or None for the local one, the path in it) for reading and
    writing Parquet through pyarrow's filesystem layer."""
    if isinstance(path, Path):
        return None, str(path)
    import pyarrow.fs as pafs

    return pafs.PyFileSystem(pafs.FSSpecHandler(path.fs)), path.path
