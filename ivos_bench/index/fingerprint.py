"""The dataset's content fingerprint: sha256 over a canonical serialisation.

The serialisation is one line per item, in a fixed order: the layout, every metadata file
(dataset.json, session.json, ImageSets) and, per sequence in id order, its frame list
(file names and byte sizes), its annotation file, mask files and trajectory files (sha256
of their bytes). Paths are relative to the root, so moving the dataset keeps the
fingerprint; changing any of these files changes it.
"""

from __future__ import annotations

import hashlib

from ivos_bench.storage import AnyPath, relative


def file_sha256(path: AnyPath) -> str:
    """sha256 hex of a file's bytes."""
    h = hashlib.sha256()
    with path.open("rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


class Fingerprint:
    """Accumulates the canonical lines; :meth:`hexdigest` gives the fingerprint."""

    def __init__(self, root: AnyPath, layout: str) -> None:
        self.root = root
        self._h = hashlib.sha256()
        self.line("layout", layout)

    def line(self, *fields: str) -> None:
        """Add one line of tab-separated fields."""
        self._h.update(("\t".join(fields) + "\n").encode("utf-8"))

    def rel(self, path: AnyPath) -> str:
        """``path`` relative to the root, POSIX style."""
        try:
            return relative(path, self.root)
        except ValueError:
            return path.as_posix()

    def file(self, kind: str, path: AnyPath, data: bytes | None = None,
             digest: str | None = None) -> None:
        """Add a file by content (``data`` when the caller already read it, or ``digest``,
        the sha256 hex of its bytes, when the caller hashed them)."""
        if digest is None:
            digest = hashlib.sha256(data).hexdigest() if data is not None else file_sha256(path)
        self.line(kind, self.rel(path), digest)

    def frames(self, names: list[str], sizes: list[int]) -> None:
        """Add a frame list: names and byte sizes (not the pixels)."""
        h = hashlib.sha256()
        for n, s in zip(names, sizes, strict=True):
            h.update(f"{n}\t{s}\n".encode())
        self.line("frames", str(len(names)), h.hexdigest())

    def hexdigest(self) -> str:
        return self._h.hexdigest()
