"""Benchmark submissions: pack a run into a zip, and extract a zip safely.

A submission zip (docs/leaderboard.md) holds::

    run.json                      the run's record (docs/runs.md), when packed from a run
    predictions/<sequence_id>/<name>.png   a results folder (indexed PNG label maps)
    SHA256SUMS                    ``<sha256>  <path>`` per file, ``sha256sum -c`` format

:func:`extract_submission` treats every zip as hostile: it never writes outside its
temporary folder, never trusts sizes in the zip headers (it streams each member with a
cap), refuses links, odd paths, duplicates, non-PNG predictions and checksum
mismatches, and never imports or runs anything from the zip. A plain zipped results
folder (``<sequence_id>/<name>.png`` at the top, as the DAVIS challenge takes it) is
accepted too; then there is nothing to check checksums against unless
``require_manifest``.
"""

from __future__ import annotations

import contextlib
import hashlib
import stat
import unicodedata
import zipfile
import zlib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import IO, Any

from ivos_bench.atomic import atomic_dir, atomic_open
from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.png import read_header
from ivos_bench.progress import progress_bar
from ivos_bench.run_folder import PREDICTIONS, RUN_JSON
from ivos_bench.storage import AnyPath, StorePath, as_path, open_binary, relative

MANIFEST_NAME = "SHA256SUMS"
#: Fixed timestamp of every zip member, so that the same inputs give the same bytes.
ZIP_DATE_TIME = (1980, 1, 1, 0, 0, 0)
_CHUNK = 1 << 16
#: Members skipped (never written) because archivers add them on their own.
_JUNK_DIRS = ("__MACOSX",)
_JUNK_FILES = (".DS_Store", "Thumbs.db", "desktop.ini")


@dataclass(frozen=True)
class ExtractLimits:
    """Caps applied while extracting a submission (bytes are decompressed bytes).

    ``max_ratio`` bounds decompressed / compressed size per member once a member has
    produced more than ``ratio_floor`` bytes (PNGs are compressed already: a real one
    barely shrinks in a zip, a zip bomb shrinks a thousandfold).
    """

    max_files: int = 200_000
    max_total_bytes: int = 8 << 30
    max_file_bytes: int = 64 << 20
    max_ratio: float = 100.0
    ratio_floor: int = 1 << 20
    max_path_length: int = 512
    max_depth: int = 16
    max_image_side: int = 16384


DEFAULT_LIMITS = ExtractLimits()


# --------------------------------------------------------------------------- checks


def _member_path(info: zipfile.ZipInfo, zip_path: Path, limits: ExtractLimits) -> PurePosixPath:
    """The member's relative path, or IvosError when it could escape or is malformed."""
    name = info.filename
    if any(ord(c) < 32 or ord(c) == 127 for c in name):
        raise IvosError(f"member {name!r} has control characters in its name", file=zip_path)
    if "\\" in name:
        raise IvosError(f"member {name!r} has a backslash in its path", file=zip_path)
    if name.startswith("/") or (len(name) > 1 and name[1] == ":"):
        raise IvosError(f"member {name!r} has an absolute path", file=zip_path)
    if len(name) > limits.max_path_length:
        raise IvosError(f"member {name[:60]!r}... has a path longer than "
                        f"{limits.max_path_length} characters", file=zip_path)
    parts = name.rstrip("/").split("/")
    if any(p in ("", ".", "..") for p in parts):
        raise IvosError(f"member {name!r} has an empty, '.' or '..' path component "
                        "(a path escaping the folder is refused)", file=zip_path)
    if len(parts) > limits.max_depth:
        raise IvosError(f"member {name!r} is nested deeper than {limits.max_depth} folders",
                        file=zip_path)
    return PurePosixPath(*parts)


def _check_member_type(info: zipfile.ZipInfo, zip_path: Path) -> None:
    mode = info.external_attr >> 16
    kind = stat.S_IFMT(mode)
    if stat.S_ISLNK(mode):
        raise IvosError(f"member {info.filename!r} is a symbolic link", file=zip_path)
    if kind not in (0, stat.S_IFREG, stat.S_IFDIR):
        raise IvosError(f"member {info.filename!r} is not a regular file or folder",
                        file=zip_path)
    if info.flag_bits & 0x1:
        raise IvosError(f"member {info.filename!r} is encrypted", file=zip_path)


def _is_junk(path: PurePosixPath) -> bool:
    return path.parts[0] in _JUNK_DIRS or path.name in _JUNK_FILES or path.name.startswith("._")


def parse_manifest(text: str, source: str | Path) -> dict[str, str]:
    """Parse ``SHA256SUMS`` text (``<64 hex>  <path>`` or ``<64 hex> *<path>`` per line)
    into {path: hex}; IvosError naming ``source`` and the line for any malformed line
    or duplicate path."""
    sums: dict[str, str] = {}
    for number, raw in enumerate(text.splitlines(), start=1):
        if not raw.strip():
            continue
        digest, sep, rest = raw.partition(" ")
        if not sep or len(digest) != 64 or any(c not in "0123456789abcdef" for c in digest.lower()):
            raise IvosError("expected '<sha256 hex>  <path>'", file=source, line=number)
        if not rest.startswith((" ", "*")) or not rest[1:]:
            raise IvosError("expected two spaces (or ' *') between checksum and path",
                            file=source, line=number)
        path = rest[1:]
        if path in sums:
            raise IvosError(f"path {path!r} is listed twice", file=source, line=number)
        sums[path] = digest.lower()
    return sums


def format_manifest(sums: dict[str, str]) -> str:
    """``SHA256SUMS`` text for {path: hex}, sorted by path (what ``sha256sum`` checks)."""
    return "".join(f"{sums[p]}  {p}\n" for p in sorted(sums))


# --------------------------------------------------------------------------- extract


def _copy_capped(src: IO[bytes], dst: IO[bytes], info: zipfile.ZipInfo,
                 zip_path: Path, limits: ExtractLimits, budget: int) -> tuple[int, str, bytes]:
    """Stream ``src`` to ``dst`` with caps; returns (bytes, sha256 hex, first 64 bytes)."""
    digest = hashlib.sha256()
    written = 0
    head = b""
    cap = min(limits.max_file_bytes, budget)
    compressed = max(info.compress_size, 1)
    while True:
        chunk = src.read(_CHUNK)
        if not chunk:
            break
        written += len(chunk)
        if written > limits.max_file_bytes:
            raise IvosError(f"member {info.filename!r} decompresses to more than "
                            f"{limits.max_file_bytes} bytes (per-file limit)", file=zip_path)
        if written > cap:
            raise IvosError(f"the submission decompresses to more than {limits.max_total_bytes} "
                            "bytes in all (total limit)", file=zip_path)
        if written > limits.ratio_floor and written / compressed > limits.max_ratio:
            raise IvosError(f"member {info.filename!r} has a compression ratio above "
                            f"{limits.max_ratio:g} (a zip bomb?)", file=zip_path)
        if len(head) < 64:
            head += chunk[: 64 - len(head)]
        digest.update(chunk)
        dst.write(chunk)
    if written != info.file_size:
        raise IvosError(f"member {info.filename!r} holds {written} bytes but its header says "
                        f"{info.file_size}", file=zip_path)
    return written, digest.hexdigest(), head


def _open_zip(zip_path: Path) -> zipfile.ZipFile:
    if not zip_path.is_file():
        raise InputUnreadable("no such submission file", file=zip_path)
    try:
        return zipfile.ZipFile(zip_path)
    except (zipfile.BadZipFile, OSError, ValueError) as exc:
        raise InputUnreadable(f"not a readable zip file ({exc})", file=zip_path) from exc


def _plan_members(zf: zipfile.ZipFile, zip_path: Path,
                  limits: ExtractLimits) -> list[tuple[zipfile.ZipInfo, PurePosixPath]]:
    """Validate names and types of every member before anything is written."""
    infos = zf.infolist()
    if len(infos) > limits.max_files:
        raise IvosError(f"the zip has {len(infos)} members, more than the limit of "
                        f"{limits.max_files}", file=zip_path)
    seen: dict[str, str] = {}
    files: list[tuple[zipfile.ZipInfo, PurePosixPath]] = []
    declared = 0
    for info in infos:
        path = _member_path(info, zip_path, limits)
        _check_member_type(info, zip_path)
        if _is_junk(path):
            continue
        # NFC + casefold: names one filesystem would store as the same file are duplicates
        key = unicodedata.normalize("NFC", str(path)).casefold()
        is_dir = info.is_dir() or stat.S_ISDIR(info.external_attr >> 16)
        if key in seen:
            if is_dir and seen[key] == "dir":
                continue
            raise IvosError(f"member {info.filename!r} appears more than once (or clashes with "
                            f"{seen[key]!r} by case or Unicode form)", file=zip_path)
        seen[key] = "dir" if is_dir else info.filename
        if is_dir:
            continue
        if info.file_size > limits.max_file_bytes:
            raise IvosError(f"member {info.filename!r} declares {info.file_size} bytes, more than "
                            f"the per-file limit of {limits.max_file_bytes}", file=zip_path)
        declared += info.file_size
        if declared > limits.max_total_bytes:
            raise IvosError(f"the zip declares more than {limits.max_total_bytes} bytes in all "
                            "(total limit)", file=zip_path)
        files.append((info, path))
    # a file and a folder of the same name (a.png and a.png/x.png) cannot both exist
    file_keys = {unicodedata.normalize("NFC", str(p)).casefold() for _, p in files}
    for _, path in files:
        for parent in path.parents:
            pkey = unicodedata.normalize("NFC", str(parent)).casefold()
            if pkey in file_keys:
                raise IvosError(f"member {str(path)!r} lies under {str(parent)!r}, which is a file",
                                file=zip_path)
    return files


def _results_prefix(paths: Iterable[PurePosixPath]) -> tuple[bool, list[str]]:
    """(packed layout?, problems): packed when the zip has run.json/SHA256SUMS/predictions/."""
    paths = list(paths)
    packed = any(p.parts[0] == PREDICTIONS and len(p.parts) > 1 for p in paths) or any(
        str(p) in (RUN_JSON, MANIFEST_NAME) for p in paths)
    problems: list[str] = []
    if packed:
        for p in paths:
            if str(p) in (RUN_JSON, MANIFEST_NAME):
                continue
            if p.parts[0] != PREDICTIONS or len(p.parts) < 3:
                problems.append(str(p))
    else:
        problems = [str(p) for p in paths if len(p.parts) < 2]
    return packed, problems


def extract_submission(zip_path: Path, dest_dir: Path, *, require_manifest: bool = False,
                       limits: ExtractLimits = DEFAULT_LIMITS) -> Path:
    """Extract a submission zip into ``dest_dir`` and return its results folder.

    ``dest_dir`` must not exist or be empty. The zip is checked member by member (see the
    module docstring) while it is streamed into a temporary sibling of ``dest_dir``,
    which becomes ``dest_dir`` only when every check passed; on any refusal an IvosError
    names the zip and the member, and nothing is left behind. Returns
    ``dest_dir/predictions`` for a packed submission, else ``dest_dir`` (a zipped
    results folder). ``run.json`` of a packed submission is kept beside ``predictions/``
    as data: nothing in the zip is imported or run.
    """
    zip_path = Path(zip_path)
    dest_dir = Path(dest_dir)
    with _open_zip(zip_path) as zf:
        members = _plan_members(zf, zip_path, limits)
        if not members:
            raise IvosError("the zip holds no files", file=zip_path)
        packed, misplaced = _results_prefix(p for _, p in members)
        if misplaced:
            where = "under predictions/<sequence>/" if packed else "in a <sequence>/ folder"
            raise IvosError(f"member {misplaced[0]!r} is not a PNG {where} "
                            f"({len(misplaced)} such)", file=zip_path)
        manifest_info = next((i for i, p in members if str(p) == MANIFEST_NAME), None)
        if require_manifest and manifest_info is None:
            raise IvosError(f"the zip has no {MANIFEST_NAME} checksum manifest", file=zip_path)
        for info, rel in members:
            if str(rel) not in (RUN_JSON, MANIFEST_NAME) and rel.suffix.lower() != ".png":
                raise IvosError(f"member {info.filename!r} is not a .png file (a submission "
                                "holds only PNG label maps, run.json and SHA256SUMS)",
                                file=zip_path)
        created = [p for p in (dest_dir.absolute(), *dest_dir.absolute().parents) if not p.exists()]
        try:
            _extract_members(zf, members, dest_dir, zip_path, limits, manifest_info is not None)
        except BaseException:
            for folder in created:  # folders made for dest_dir's parents, innermost first
                with contextlib.suppress(OSError):
                    folder.rmdir()
            raise
    return dest_dir / PREDICTIONS if packed else dest_dir


def _extract_members(zf: zipfile.ZipFile, members: list[tuple[zipfile.ZipInfo, PurePosixPath]],
                     dest_dir: Path, zip_path: Path, limits: ExtractLimits,
                     has_manifest: bool) -> None:
    """Stream every member into a temporary folder that becomes ``dest_dir`` on success."""
    sums: dict[str, str] = {}
    with atomic_dir(dest_dir) as tmp:
        root = tmp.resolve()
        budget = limits.max_total_bytes
        for info, rel in progress_bar(members, desc="extracting submission", unit="file",
                                      leave=False):
            target = root.joinpath(*rel.parts)
            target.parent.mkdir(parents=True, exist_ok=True)
            # defence in depth: the parent we write into must still lie inside root
            if not target.parent.resolve().is_relative_to(root):
                raise IvosError(f"member {info.filename!r} would be written outside the "
                                "extraction folder", file=zip_path)
            try:
                with zf.open(info) as src, open(target, "xb") as dst:
                    size, digest, head = _copy_capped(src, dst, info, zip_path, limits, budget)
            except (zipfile.BadZipFile, zlib.error, EOFError, NotImplementedError,
                    RuntimeError, ValueError) as exc:
                raise IvosError(f"member {info.filename!r} cannot be decompressed ({exc})",
                                file=zip_path) from exc
            budget -= size
            sums[str(rel)] = digest
            if str(rel) not in (RUN_JSON, MANIFEST_NAME):
                _check_png(head, info, zip_path, limits)
        if has_manifest:
            _verify_manifest(root / MANIFEST_NAME, sums, zip_path)


def _check_png(head: bytes, info: zipfile.ZipInfo, zip_path: Path,
               limits: ExtractLimits) -> None:
    try:
        width, height, _, _ = read_header(head)
    except ValueError as exc:
        raise IvosError(f"member {info.filename!r}: {exc}", file=zip_path) from exc
    if max(width, height) > limits.max_image_side:
        raise IvosError(f"member {info.filename!r} is {width}x{height} pixels, larger than "
                        f"{limits.max_image_side} on a side", file=zip_path)


def _verify_manifest(manifest: Path, sums: dict[str, str], zip_path: Path) -> None:
    source = f"{zip_path}:{MANIFEST_NAME}"
    try:
        text = manifest.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise IvosError("the checksum manifest is not UTF-8 text", file=source) from exc
    listed = parse_manifest(text, source)
    present = {p: h for p, h in sums.items() if p != MANIFEST_NAME}
    for path, digest in sorted(present.items()):
        if path not in listed:
            raise IvosError(f"{path!r} is in the zip but not in the manifest", file=source)
        if listed[path] != digest:
            raise IvosError(f"checksum mismatch for {path!r}: manifest {listed[path][:12]}..., "
                            f"file {digest[:12]}...", file=source)
    missing = sorted(set(listed) - set(present))
    if missing:
        raise IvosError(f"{missing[0]!r} is listed in the manifest but missing from the zip "
                        f"({len(missing)} missing)", file=source)


# --------------------------------------------------------------------------- pack


def write_zip(out: Path, files: Mapping[str, AnyPath | bytes]) -> dict[str, str]:
    """Write a deterministic zip: ``files`` maps member path -> source file (local or in a
    store) or bytes.

    Members are written in sorted order, dated :data:`ZIP_DATE_TIME`, mode 0644,
    deflated at level 9, and a ``SHA256SUMS`` manifest of them all comes last, so that
    the same inputs give the same bytes. Files are streamed (not held in memory); the
    zip is written atomically, with ``open``'s mode (0o666 less the umask). Returns
    {member: sha256 hex}.
    """
    sums: dict[str, str] = {}
    with atomic_open(out) as fh, zipfile.ZipFile(fh, "w") as zf:
        for name in sorted(files):
            src = files[name]
            with zf.open(_zip_info(name), "w") as dst:
                sums[name] = _copy_hashing(src, dst)
        with zf.open(_zip_info(MANIFEST_NAME), "w") as dst:
            dst.write(format_manifest(sums).encode("utf-8"))
    return sums


def _zip_info(name: str) -> zipfile.ZipInfo:
    info = zipfile.ZipInfo(name, date_time=ZIP_DATE_TIME)
    info.compress_type = zipfile.ZIP_DEFLATED
    # the level attribute is private before Python 3.13; set both spellings
    level = "compress_level" if "compress_level" in zipfile.ZipInfo.__slots__ else "_compresslevel"
    setattr(info, level, 9)
    info.create_system = 3
    info.external_attr = (stat.S_IFREG | 0o644) << 16
    return info


def _copy_hashing(src: AnyPath | bytes, dst: IO[bytes]) -> str:
    digest = hashlib.sha256()
    if isinstance(src, bytes):
        digest.update(src)
        dst.write(src)
        return digest.hexdigest()
    with open_binary(src) as fh:
        while chunk := fh.read(_CHUNK):
            digest.update(chunk)
            dst.write(chunk)
    return digest.hexdigest()


# --------------------------------------------------------------------------- submit


@dataclass(frozen=True)
class PackSummary:
    """What :func:`pack_submission` wrote: prediction files, sequences, the zip's sha256."""

    path: Path
    files: int
    sequences: int
    sha256: str


def check_predictions(results_dir: str | AnyPath, idx: Any, units: list[Any]
                      ) -> dict[str, AnyPath]:
    """Check a results folder against the plan ``units`` on index ``idx`` and return
    {``<sequence_id>/<name>.png``: file} of every prediction in it.

    Refused (IvosError naming the file and frame): a scored frame without a prediction; a
    prediction of the wrong size, not a label PNG, or with values that are not the
    sequence's object ids (0/255 stands for the one scored object); a file that is not a
    ``.png`` of a frame of the index, or a link. ``results_dir`` may be in a store (a
    URI): it is listed once, each PNG read on its own.
    """
    from ivos_bench.evaluate import prediction_path
    from ivos_bench.masks import read_label_png
    from ivos_bench.metrics.labels import prediction_labels

    results_dir = as_path(results_dir)
    if not results_dir.is_dir():
        raise IvosError("the run has no predictions/ folder", file=results_dir)
    if isinstance(results_dir, StorePath):
        results_dir = results_dir.listed()  # one listing answers the checks below
    scored: dict[tuple[str, int], set[int]] = {}
    for unit in units:
        for ev in unit.evaluations:
            for f in ev.frame_indices:
                scored.setdefault((ev.sequence_id, int(f)), set()).update(
                    int(o) for o in ev.object_ids)
    frames: dict[str, dict[int, tuple[str, int, int]]] = {}
    allowed: dict[str, set[int]] = {}
    for seq in sorted({s for s, _ in scored}):
        table = idx.frames(sequence=seq)
        frames[seq] = {int(r["frame_index"]): (str(r["name"]), int(r["height"]), int(r["width"]))
                       for r in table.to_dict(orient="records")}
        allowed[seq] = {int(o) for o in idx.objects(sequence=seq)["object_id"]}
    missing = [(s, f) for s, f in sorted(scored)
               if not prediction_path(results_dir, s, frames[s][f][0]).is_file()]
    if missing:
        seq, f = missing[0]
        raise IvosError(f"{len(missing)} scored frame(s) have no prediction, e.g. "
                        f"{seq}/{frames[seq][f][0]}.png", file=results_dir, frame=f)
    for seq, f in progress_bar(sorted(scored), desc="checking predictions", unit="frame",
                               leave=False):
        name, height, width = frames[seq][f]
        path = prediction_path(results_dir, seq, name)
        arr = read_label_png(path)
        if arr.shape != (height, width):
            raise IvosError(f"prediction is {arr.shape[1]}x{arr.shape[0]}, the frame is "
                            f"{width}x{height}", file=path, frame=f)
        prediction_labels(arr, sorted(scored[(seq, f)]), allowed_ids=allowed[seq],
                          source=str(path), frame=f)
    return _index_files(results_dir, idx)


def _index_files(results_dir: AnyPath, idx: Any) -> dict[str, AnyPath]:
    """Every file of the results folder, each checked to be a PNG of a frame of the index."""
    names: dict[str, set[str]] = {}
    table = idx.frames()
    for seq, name in zip(table["sequence_id"], table["name"], strict=True):
        names.setdefault(str(seq), set()).add(str(name))
    found: dict[str, AnyPath] = {}
    below: list[AnyPath] = []  # a store has no links
    below.extend(sorted(results_dir.rglob("*")) if isinstance(results_dir, Path)
                 else sorted(results_dir.glob("**/*")))
    for path in below:
        rel = relative(path, results_dir)
        if isinstance(path, Path) and path.is_symlink():
            raise IvosError("a prediction is a symbolic link; links are not packed", file=path)
        if path.is_dir():
            continue
        seq, _, file_name = rel.rpartition("/")
        stem, dot, ext = file_name.rpartition(".")
        if not dot or ext != "png":
            raise IvosError("not a .png prediction (a results folder holds "
                            "<sequence_id>/<name>.png only)", file=path)
        if seq not in names or stem not in names[seq]:
            raise IvosError(f"not a frame of the index (sequence {seq or '-'!r}, name "
                            f"{stem!r})", file=path)
        found[rel] = path
    return found


def pack_submission(run_dir: str | AnyPath, out: str | Path, *,
                    index: str | AnyPath | None = None) -> PackSummary:
    """Check the run at ``run_dir`` and write the submission zip ``out``.

    The run must be complete, not an oracle, cover whole splits and match its index
    (``index``, else the one run.json names; one is required): same dataset fingerprint,
    the protocol's plan; then :func:`check_predictions`. The zip holds ``run.json``,
    ``predictions/...`` and ``SHA256SUMS``, written by :func:`write_zip` (same run, same
    bytes). ``run_dir`` and ``index`` may be URIs (``s3://...``); ``out`` is local.
    """
    from ivos_bench.leaderboard.from_run import raise_missing_index
    from ivos_bench.leaderboard.run_record import (
        check_complete,
        check_not_oracle,
        check_plan,
        check_whole_splits,
        open_run_index,
        plan_of,
        read_run,
    )

    run = read_run(run_dir)
    check_not_oracle(run)
    check_complete(run)
    check_whole_splits(run)
    idx = open_run_index(run, index)
    if idx is None:
        raise_missing_index(run)
    units = plan_of(run, idx)
    check_plan(run, units)
    predictions = check_predictions(run.run_dir / PREDICTIONS, idx, units)
    files: dict[str, AnyPath | bytes] = {f"{PREDICTIONS}/{rel}": p
                                         for rel, p in predictions.items()}
    files[RUN_JSON] = run.path
    out = Path(out)
    write_zip(out, files)
    digest = hashlib.sha256(out.read_bytes()).hexdigest()
    sequences = len({rel.rpartition("/")[0] for rel in predictions})
    return PackSummary(out, len(predictions), sequences, digest)
