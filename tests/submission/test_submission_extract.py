"""extract_submission on good and hostile zips: every refusal, and nothing written outside."""

from __future__ import annotations

import hashlib
import io
import stat
import struct
import zipfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from PIL import Image

from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.submission import (
    MANIFEST_NAME,
    ExtractLimits,
    extract_submission,
    format_manifest,
    parse_manifest,
    write_zip,
)


def label_png(values: list[list[int]]) -> bytes:
    image = Image.fromarray(np.asarray(values, dtype=np.uint8), mode="P")
    image.putpalette([0, 0, 0, 128, 0, 0, 0, 128, 0] + [0] * (256 * 3 - 9))
    out = io.BytesIO()
    image.save(out, format="PNG")
    return out.getvalue()


PNG = label_png([[0, 1], [1, 0]])


def raw_zip(path: Path, members: list[tuple[str | zipfile.ZipInfo, bytes]],
            compression: int = zipfile.ZIP_STORED) -> Path:
    """A zip with exactly these members (duplicates and odd names allowed)."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # zipfile warns on duplicate names; we want them
        with zipfile.ZipFile(path, "w", compression=compression) as zf:
            for name, data in members:
                zf.writestr(name, data)
    return path


def with_manifest(members: dict[str, bytes]) -> list[tuple[str | zipfile.ZipInfo, bytes]]:
    sums = {name: hashlib.sha256(data).hexdigest() for name, data in members.items()}
    return [*members.items(), (MANIFEST_NAME, format_manifest(sums).encode())]


def listing(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


@pytest.fixture
def work(tmp_path: Path) -> Path:
    (tmp_path / "zips").mkdir()
    return tmp_path


def refuse(work: Path, zip_path: Path, match: str, **kwargs: object) -> IvosError:
    """Extraction must raise IvosError matching ``match`` and leave no trace at all."""
    before = listing(work)
    with pytest.raises(IvosError, match=match) as info:
        extract_submission(zip_path, work / "out", **kwargs)  # type: ignore[arg-type]
    assert listing(work) == before, "a refused extraction left files behind"
    assert str(zip_path) in str(info.value)
    return info.value


def test_packed_submission_round_trip(work: Path) -> None:
    run_json = b'{"schema": "ivos-bench-run"}'
    files: dict[str, Path | bytes] = {
        "run.json": run_json,
        "predictions/tasks/pouring/robot/s01/000003.png": PNG,
        "predictions/bear/00001.png": label_png([[1, 1], [0, 0]]),
    }
    zip_path = work / "zips" / "sub.zip"
    sums = write_zip(zip_path, files)
    assert set(sums) == set(files)
    results = extract_submission(zip_path, work / "out")
    assert results == work / "out" / "predictions"
    assert (results / "tasks/pouring/robot/s01/000003.png").read_bytes() == PNG
    assert (work / "out" / "run.json").read_bytes() == run_json
    assert parse_manifest((work / "out" / MANIFEST_NAME).read_text(), "m") == sums


def test_write_zip_is_deterministic_and_sorted(work: Path) -> None:
    a = work / "a.png"
    a.write_bytes(PNG)
    files: dict[str, Path | bytes] = {"predictions/z/1.png": a, "predictions/b/0.png": PNG,
                                      "run.json": b"{}"}
    write_zip(work / "zips" / "one.zip", files)
    import os

    os.utime(a, (1_000_000, 1_000_000))  # a different mtime must not change a byte
    write_zip(work / "zips" / "two.zip", dict(reversed(list(files.items()))))
    one = (work / "zips" / "one.zip").read_bytes()
    assert one == (work / "zips" / "two.zip").read_bytes()
    with zipfile.ZipFile(io.BytesIO(one)) as zf:
        names = zf.namelist()
        assert names == [*sorted(files), MANIFEST_NAME]
        assert {i.date_time for i in zf.infolist()} == {(1980, 1, 1, 0, 0, 0)}


def test_plain_results_folder_zip(work: Path) -> None:
    zip_path = raw_zip(work / "zips" / "plain.zip", [("bear/00000.png", PNG),
                                                      ("bear/", b""), ("__MACOSX/._x", b"junk")])
    results = extract_submission(zip_path, work / "out")
    assert results == work / "out"
    assert listing(results) == ["bear", "bear/00000.png"]


@pytest.mark.parametrize("name", ["../evil.png", "predictions/../../evil.png", "a/../../b.png",
                                  "bear/./x.png", "bear//x.png"])
def test_escaping_paths_are_refused(work: Path, name: str) -> None:
    zip_path = raw_zip(work / "zips" / "bad.zip", [("bear/00000.png", PNG), (name, PNG)])
    refuse(work, zip_path, "path component")
    assert not (work / "evil.png").exists() and not (work.parent / "evil.png").exists()


@pytest.mark.parametrize("name", ["/etc/evil.png", "C:/evil.png", "C:evil/x.png"])
def test_absolute_paths_are_refused(work: Path, name: str) -> None:
    refuse(work, raw_zip(work / "zips" / "abs.zip", [(name, PNG)]), "absolute path")


def test_backslash_and_control_characters_are_refused(work: Path) -> None:
    refuse(work, raw_zip(work / "zips" / "bs.zip", [("bear\\..\\x.png", PNG)]), "backslash")
    refuse(work, raw_zip(work / "zips" / "nl.zip", [("bear/x\n.png", PNG)]), "control")


def test_symlinks_are_refused(work: Path) -> None:
    info = zipfile.ZipInfo("bear/00000.png")
    info.create_system = 3
    info.external_attr = (stat.S_IFLNK | 0o777) << 16
    zip_path = raw_zip(work / "zips" / "link.zip", [(info, b"/etc/passwd")])
    refuse(work, zip_path, "symbolic link")


def test_special_files_are_refused(work: Path) -> None:
    info = zipfile.ZipInfo("bear/fifo.png")
    info.create_system = 3
    info.external_attr = (stat.S_IFIFO | 0o644) << 16
    refuse(work, raw_zip(work / "zips" / "fifo.zip", [(info, PNG)]), "not a regular file")


def test_zip_bomb_ratio_is_refused(work: Path) -> None:
    bomb = PNG + b"\0" * (3 << 20)  # a valid PNG start, then megabytes of zeros
    zip_path = raw_zip(work / "zips" / "bomb.zip", [("bear/00000.png", bomb)], zipfile.ZIP_DEFLATED)
    refuse(work, zip_path, "compression ratio")


def test_per_file_and_total_limits(work: Path) -> None:
    big = raw_zip(work / "zips" / "big.zip", [("bear/00000.png", PNG + b"x" * 5000)])
    refuse(work, big, "per-file limit", limits=ExtractLimits(max_file_bytes=4096))
    many = raw_zip(work / "zips" / "many.zip",
                   [(f"bear/{i:05d}.png", PNG + b"x" * 900) for i in range(5)])
    refuse(work, many, "total limit", limits=ExtractLimits(max_total_bytes=3000))


def test_lying_size_header_is_refused(work: Path) -> None:
    zip_path = raw_zip(work / "zips" / "lie.zip", [("bear/00000.png", PNG + b"x" * 5000)])
    data = bytearray(zip_path.read_bytes())
    # claim 100 uncompressed bytes in the local header and the central directory
    struct.pack_into("<I", data, data.find(b"PK\x03\x04") + 22, 100)
    struct.pack_into("<I", data, data.find(b"PK\x01\x02") + 24, 100)
    zip_path.write_bytes(bytes(data))
    refuse(work, zip_path, "cannot be decompressed|header says",
           limits=ExtractLimits(max_file_bytes=4096))


def test_too_many_files(work: Path) -> None:
    zip_path = raw_zip(work / "zips" / "n.zip", [(f"bear/{i}.png", PNG) for i in range(4)])
    refuse(work, zip_path, "more than the limit of 3", limits=ExtractLimits(max_files=3))


def test_non_png_content_is_refused(work: Path) -> None:
    refuse(work, raw_zip(work / "zips" / "txt.zip", [("bear/00000.png", b"#!/bin/sh\nrm -rf /")]),
           "bad signature")
    refuse(work, raw_zip(work / "zips" / "py.zip", [("bear/evil.py", b"import os")]),
           "not a .png file")
    broken = bytearray(PNG)
    broken[20] ^= 0xFF  # inside IHDR: its CRC no longer matches
    refuse(work, raw_zip(work / "zips" / "crc.zip", [("bear/00000.png", bytes(broken))]), "CRC")
    refuse(work, raw_zip(work / "zips" / "top.zip", [("00000.png", PNG)]), "sequence")


def test_duplicate_names_are_refused(work: Path) -> None:
    dup = raw_zip(work / "zips" / "dup.zip", [("bear/00000.png", PNG), ("bear/00000.png", PNG)])
    refuse(work, dup, "more than once")
    case = raw_zip(work / "zips" / "case.zip", [("bear/a.png", PNG), ("Bear/A.png", PNG)])
    refuse(work, case, "more than once")
    nested = raw_zip(work / "zips" / "nest.zip", [("bear/a.png", PNG), ("bear/a.png/b.png", PNG)])
    refuse(work, nested, "which is a file")


def test_manifest_mismatch_missing_and_unlisted(work: Path) -> None:
    members = {"predictions/bear/00000.png": PNG, "run.json": b"{}"}
    good = with_manifest(members)
    tampered = [(n, label_png([[1, 1], [1, 1]]) if n == "predictions/bear/00000.png" else d)
                for n, d in good]
    refuse(work, raw_zip(work / "zips" / "t.zip", tampered), "checksum mismatch")
    extra = [*good, ("predictions/bear/00001.png", PNG)]
    refuse(work, raw_zip(work / "zips" / "e.zip", extra), "not in the manifest")
    missing = [(n, d) for n, d in good if n != "run.json"]
    refuse(work, raw_zip(work / "zips" / "m.zip", missing), "missing from the zip")
    garbage = [*members.items(), (MANIFEST_NAME, b"not a checksum line\n")]
    refuse(work, raw_zip(work / "zips" / "g.zip", garbage), "sha256")
    no_manifest = raw_zip(work / "zips" / "nm.zip", list(members.items()))
    refuse(work, no_manifest, "no SHA256SUMS", require_manifest=True)
    assert extract_submission(raw_zip(work / "zips" / "ok.zip", good), work / "ok").is_dir()


def test_stray_file_in_packed_layout_is_refused(work: Path) -> None:
    members = with_manifest({"predictions/bear/00000.png": PNG, "setup.py": b"import os"})
    refuse(work, raw_zip(work / "zips" / "s.zip", members), "setup.py")


def test_unreadable_and_existing_destination(work: Path) -> None:
    not_zip = work / "zips" / "x.zip"
    not_zip.write_bytes(b"hello")
    with pytest.raises(InputUnreadable, match="not a readable zip"):
        extract_submission(not_zip, work / "out")
    with pytest.raises(InputUnreadable, match="no such"):
        extract_submission(work / "zips" / "nope.zip", work / "out")
    (work / "out").mkdir()
    (work / "out" / "keep.txt").write_text("mine")
    zip_path = raw_zip(work / "zips" / "ok.zip", [("bear/00000.png", PNG)])
    with pytest.raises(IvosError, match="not empty"):
        extract_submission(zip_path, work / "out")
    assert listing(work / "out") == ["keep.txt"]


NAME_CHARS = st.sampled_from(list("ab./\\:\n~ "))
MEMBER_NAMES = st.builds(lambda stem, png: stem + (".png" if png else ""),
                         st.text(alphabet=NAME_CHARS, min_size=1, max_size=12), st.booleans())


@settings(max_examples=80, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(names=st.lists(MEMBER_NAMES, min_size=1, max_size=4))
def test_any_member_names_never_escape(tmp_path_factory: pytest.TempPathFactory,
                                       names: list[str]) -> None:
    base = tmp_path_factory.mktemp("prop")
    zip_path = raw_zip(base / "z.zip", [(n, PNG) for n in names])
    try:
        results = extract_submission(zip_path, base / "out" / "inner")
    except IvosError:
        assert listing(base) == ["z.zip"]
        return
    root = (base / "out" / "inner").resolve()
    assert results.resolve().is_relative_to(root)
    outside = [p for p in base.rglob("*") if p.is_file() and p != zip_path]
    assert all(p.resolve().is_relative_to(root) for p in outside)


@given(st.dictionaries(st.text(alphabet=st.characters(blacklist_categories=("Cc", "Cs")),
                               min_size=1, max_size=20).filter(lambda s: s.strip() == s),
                       st.binary(max_size=8).map(lambda b: hashlib.sha256(b).hexdigest()),
                       max_size=6))
def test_manifest_format_parse_round_trip(sums: dict[str, str]) -> None:
    assert parse_manifest(format_manifest(sums), "SHA256SUMS") == sums
