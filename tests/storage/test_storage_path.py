"""ivos_bench.storage: URIs to paths, StorePath's pathlib subset, listings, globbing,
storage options, and writes (on memory://, which needs no server)."""

from __future__ import annotations

import pickle
import uuid
from pathlib import Path, PurePosixPath

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ivos_bench.errors import IvosError
from ivos_bench.storage import (
    StorePath,
    as_path,
    is_uri,
    output_dir,
    parse_storage_option,
    read_head,
    relative,
    write_bytes,
)

_NAME = st.text(alphabet="abcXYZ019_-.", min_size=1, max_size=8).filter(
    lambda s: s not in (".", "..") and not s.startswith("."))


def _mem() -> StorePath:
    p = as_path(f"memory://t-{uuid.uuid4().hex[:8]}/root")
    assert isinstance(p, StorePath)
    return p


def _tree(root: StorePath | Path, files: dict[str, bytes]) -> None:
    for rel, data in files.items():
        dst = root / rel
        if isinstance(dst, Path):
            dst.parent.mkdir(parents=True, exist_ok=True)
        dst.write_bytes(data)


TREE = {"a/b/c.txt": b"hello", "a/d.bin": b"xy", "a/b/e/f.json": b"{}", "g.txt": b"",
        "teaching/mug/mug1/scale/indoor/session.json": b"{}",
        "teaching/mug/mug1/scale/session.json": b"{}", "x/.hidden": b"h"}


@pytest.mark.parametrize(("text", "kind"), [
    ("/data/ivos", Path), ("relative/dir", Path), ("C:\\data", Path), ("file:///tmp/x", Path),
    ("memory://bucket/x", StorePath), ("simplecache::memory://bucket/x", StorePath)])
def test_as_path_kinds(text: str, kind: type) -> None:
    p = as_path(text)
    assert isinstance(p, kind)
    assert is_uri(text) == (kind is StorePath or text.startswith("file://"))


def test_file_uri_is_the_local_path() -> None:
    assert as_path("file:///tmp/x/y") == Path("/tmp/x/y")


def test_str_is_the_uri_and_round_trips() -> None:
    root = _mem()
    child = root / "a" / "b.txt"
    assert str(child) == str(root) + "/a/b.txt"
    assert as_path(str(child)) == child
    assert str(child.parent.parent) == str(root)


@given(st.lists(_NAME, min_size=1, max_size=5))
@settings(max_examples=60, deadline=None)
def test_pure_parts_agree_with_pathlib(names: list[str]) -> None:
    root = as_path("memory://pure/base")
    assert isinstance(root, StorePath)
    p = root.joinpath(*names)
    ref = PurePosixPath("base", *names)
    assert (p.name, p.stem, p.suffix, p.suffixes) == (ref.name, ref.stem, ref.suffix,
                                                      ref.suffixes)
    assert p.relative_to(root) == PurePosixPath(*names)
    assert relative(p, root) == "/".join(names)
    assert p.parent == root.joinpath(*names[:-1])


def test_join_refuses_absolute_and_uri() -> None:
    root = _mem()
    with pytest.raises(ValueError):
        root / "/etc/passwd"
    with pytest.raises(ValueError):
        root / "s3://other/x"


def test_relative_refuses_a_path_elsewhere() -> None:
    with pytest.raises(ValueError):
        relative(_mem() / "x", _mem())
    with pytest.raises(ValueError):
        relative(_mem(), Path("/tmp"))


def _answers(root: StorePath | Path) -> dict[str, object]:
    out: dict[str, object] = {}
    for rel in [*TREE, "a", "a/b", "a/b/e", "missing", "a/missing.txt", "teaching/mug"]:
        p = root / rel
        out[rel] = (p.exists(), p.is_dir(), p.is_file(),
                    p.stat().st_size if p.is_file() else None,
                    sorted(c.name for c in p.iterdir()) if p.is_dir() else None)
    return out


def test_listing_answers_like_the_store_and_the_disk(tmp_path: Path) -> None:
    root = _mem()
    _tree(root, TREE)
    _tree(tmp_path, TREE)
    listed = root.listed()
    assert _answers(listed) == _answers(root) == _answers(tmp_path)


def test_listing_is_a_snapshot() -> None:
    root = _mem()
    _tree(root, TREE)
    listed = root.listed()
    (root / "later.txt").write_bytes(b"1")
    assert (root / "later.txt").exists()
    assert not (listed / "later.txt").exists()  # documented: a listing is a snapshot


@pytest.mark.parametrize("pattern", ["*", "a/*", "a/**/*.json", "**/session.json",
                                     "teaching/*/*/*/*/session.json", "*/**/session.json",
                                     "a/b/?.txt", "[ag]*", "nothing/*"])
def test_glob_matches_pathlib(tmp_path: Path, pattern: str) -> None:
    root = _mem()
    _tree(root, TREE)
    _tree(tmp_path, TREE)
    want = sorted(relative(p, tmp_path) for p in tmp_path.glob(pattern))
    assert sorted(relative(p, root) for p in root.glob(pattern)) == want
    assert sorted(relative(p, root) for p in root.listed().glob(pattern)) == want


def test_reads_and_ranges() -> None:
    root = _mem()
    (root / "f.bin").write_bytes(bytes(range(100)))
    assert (root / "f.bin").read_range(10, 13) == bytes([10, 11, 12])
    assert read_head(root / "f.bin", 1000) == bytes(range(100))
    with (root / "f.bin").open("rb") as fh:
        assert fh.read(2) == b"\x00\x01"
    (root / "t.txt").write_text("é\n")
    assert (root / "t.txt").read_text() == "é\n"
    with (root / "t.txt").open("r") as fh:
        assert fh.read() == "é\n"


def test_pickle_keeps_the_path_not_the_listing() -> None:
    root = _mem()
    _tree(root, TREE)
    p = root.listed() / "a"
    back = pickle.loads(pickle.dumps(p))
    assert back == p and str(back) == str(p)
    assert back._listing is None
    assert sorted(c.name for c in back.iterdir()) == ["b", "d.bin"]


def test_write_bytes_dispatches(tmp_path: Path) -> None:
    write_bytes(tmp_path / "a.bin", b"1")
    assert (tmp_path / "a.bin").read_bytes() == b"1"
    assert not list(tmp_path.glob(".*"))  # the local write left no temp sibling
    root = _mem()
    write_bytes(root / "a.bin", b"2")
    assert (root / "a.bin").read_bytes() == b"2"


def test_output_dir_in_a_store() -> None:
    root = _mem()
    out = root / "index"
    with output_dir(out, commit="meta/info.json") as d:
        (d / "t.parquet").write_bytes(b"t")
        (d / "meta/info.json").write_bytes(b"{}")
    assert (out / "meta/info.json").exists()
    with pytest.raises(IvosError, match="not empty"), output_dir(out):
        pass
    with pytest.raises(RuntimeError), output_dir(out, force=True, commit="meta/info.json") as d:
        (d / "half.parquet").write_bytes(b"h")
        raise RuntimeError("the build failed")
    assert not out.exists()  # a failed write leaves no partial folder behind
    with output_dir(out, force=True) as d:
        (d / "new.parquet").write_bytes(b"n")
    assert sorted(p.name for p in out.iterdir()) == ["new.parquet"]


@pytest.mark.parametrize(("text", "want"), [
    ("endpoint_url=http://localhost:9000", ("endpoint_url", "http://localhost:9000")),
    ("anon=true", ("anon", True)), ("default_block_size=1048576", ("default_block_size", 1048576)),
    ('key="123"', ("key", "123")), ("secret=a=b", ("secret", "a=b")),
    ('client_kwargs={"region_name": "eu-west-1"}', ("client_kwargs", {"region_name": "eu-west-1"})),
    ("profile=", ("profile", ""))])
def test_parse_storage_option(text: str, want: tuple[str, object]) -> None:
    assert parse_storage_option(text) == want


@pytest.mark.parametrize("text", ["novalue", "=x", "bad key=1", "1x=2"])
def test_parse_storage_option_refuses(text: str) -> None:
    with pytest.raises(IvosError, match="KEY=VALUE"):
        parse_storage_option(text)


def test_unknown_protocol_is_a_clear_error() -> None:
    with pytest.raises(IvosError, match="cannot open nosuchproto://x"):
        as_path("nosuchproto://x")


def test_listing_of_a_missing_folder_or_a_file() -> None:
    root = _mem()
    _tree(root, TREE)
    missing = (root / "nothing").listed()
    assert not missing.exists() and not missing.is_dir()
    one = (root / "a/d.bin").listed()
    assert one.is_file() and not one.is_dir() and one.stat().st_size == 2


@pytest.mark.parametrize(("uri", "package", "extra"), [
    ("gs://bucket/ivos", "gcsfs", "gcs"), ("az://container/ivos", "adlfs", "azure")])
def test_a_missing_store_package_names_the_extra(uri: str, package: str, extra: str) -> None:
    import importlib.util

    if importlib.util.find_spec(package) is not None:
        pytest.skip(f"{package} is installed: the URI opens")
    with pytest.raises(IvosError, match=rf"pip install 'ivos-bench\[{extra}\]'"):
        as_path(uri)
