"""Reads from a store go per file, as needed: ``index`` reads each annotation, way-point
and metadata file once (``dataset.json`` twice: layout detection, then the loader) and,
of the frames, only the first bytes of the first and last frame of each sequence (their
size); no folder is downloaded and no file read twice."""

from __future__ import annotations

import uuid
from collections import Counter
from pathlib import Path

import pytest
from fsspec.implementations.memory import MemoryFileSystem

from ivos_bench.index.build import build_index
from ivos_bench.jpeg_header import HEAD_BYTES
from ivos_bench.storage import as_path
from ivos_bench.synth import generate


@pytest.fixture(scope="module")
def world(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("w") / "raw"
    generate(root, "tiny", 0, "raw", progress=False)
    return root


def test_index_reads_each_file_once_and_frames_by_their_head(
        world: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    base = f"memory://reads-{uuid.uuid4().hex[:8]}"
    files = [p for p in world.rglob("*") if p.is_file()]
    for p in files:
        (as_path(f"{base}/world") / p.relative_to(world).as_posix()).write_bytes(p.read_bytes())
    reads: list[tuple[str, int | None, int | None]] = []
    original = MemoryFileSystem.cat_file

    def counting(self: MemoryFileSystem, path: str, start: int | None = None,
                 end: int | None = None, **kw: object) -> bytes:
        reads.append((self._strip_protocol(path), start, end))
        return original(self, path, start=start, end=end, **kw)

    opened = MemoryFileSystem._open

    def counting_open(self: MemoryFileSystem, path: str, mode: str = "rb",
                      *args: object, **kw: object) -> object:
        if "r" in mode:
            reads.append((self._strip_protocol(path), None, None))  # a whole-file read
        return opened(self, path, mode, *args, **kw)

    monkeypatch.setattr(MemoryFileSystem, "cat_file", counting)
    monkeypatch.setattr(MemoryFileSystem, "_open", counting_open)
    info = build_index(f"{base}/world", f"{base}/world.index", workers=1)
    frame_reads = [r for r in reads if "/frames/" in r[0]]
    other = Counter(r[0] for r in reads if "/frames/" not in r[0])
    detection = other.pop(f"{base.removeprefix('memory:/')}/world/dataset.json")
    assert detection == 2  # layout detection reads it, then the loader
    assert all(n == 1 for n in other.values()), other  # no other file read twice
    assert all(start == 0 and end is not None and end <= HEAD_BYTES
               for _, start, end in frame_reads), frame_reads  # headers only
    assert len(frame_reads) <= 2 * info.counts["sequences"]
    assert len({r[0] for r in frame_reads}) == len(frame_reads)
    total_frames = sum(1 for p in files if p.parent.name == "frames")
    assert len(frame_reads) < total_frames
