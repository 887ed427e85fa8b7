"""The FBMS ground-truth definition file, ``GroundTruth/<sequence>Def.dat``
(docs/data-layout.md §4): a reader with located errors and a writer.

The file is a list of labelled fields, one label line then its value line(s)::

    Ground truth definition file; do not change!
    Total number of regions:            N
    Scale of region k:                  the region's code, k = 0..N-1 (grey value in a
                                        PGM, red * 65536 + green * 256 + blue in a PPM)
    Confusion penality matrix           N rows of N numbers
    Total number of frames in this shot:            T
    Total number of labeled frames for this shot:   K
    Frame number: / File name: / Input file name:   K times: the 0-based frame, the
                                                    ground-truth image, the frame's image

Blank lines between fields are optional; labels are matched without their case and
trailing colon; ``Input file name`` may be missing. Region 0 is the background.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.storage import AnyPath, as_path

HEADER = "Ground truth definition file; do not change!"
#: The most regions a sequence may have: region k becomes object id k (uint8 label maps,
#: 255 is void), region 0 is the background.
MAX_REGIONS = 255
_REGION = re.compile(r"(?:scale|colou?r) of region (\d+)$")


@dataclass(frozen=True)
class LabelledFrame:
    """One labelled frame: ``frame`` its 0-based number in the shot, ``gt_file`` the
    ground-truth image (relative to the Def.dat's folder), ``input_file`` the frame's
    image as the Def.dat names it (None: not given); ``line`` the line of ``Frame
    number:`` (0: not read from a file)."""

    frame: int
    gt_file: str
    input_file: str | None = None
    line: int = field(default=0, compare=False)


@dataclass(frozen=True)
class DefFile:
    """A parsed Def.dat: ``regions`` the code of region k at position k (0 = background),
    ``penalties`` the N x N confusion penalty matrix, ``num_frames`` the shot's frame
    count, ``frames`` the labelled frames in file order."""

    regions: tuple[int, ...]
    penalties: tuple[tuple[float, ...], ...]
    num_frames: int
    frames: tuple[LabelledFrame, ...]


class _Lines:
    """The file's non-blank lines with their 1-based numbers."""

    def __init__(self, text: str, file: object | None) -> None:
        self.items = [(n, s.strip()) for n, s in enumerate(text.splitlines(), 1) if s.strip()]
        self.pos = 0
        self.file = file
        self.last = len(text.splitlines())

    def error(self, message: str, line: int | None = None) -> IvosError:
        return IvosError(message, file=self.file, line=line)

    def peek(self) -> tuple[int, str] | None:
        return self.items[self.pos] if self.pos < len(self.items) else None

    def next(self, what: str) -> tuple[int, str]:
        got = self.peek()
        if got is None:
            raise self.error(f"file ends where {what} was expected", self.last)
        self.pos += 1
        return got

    def label(self, name: str) -> int:
        n, s = self.next(f"{name!r}")
        if _norm(s) != _norm(name):
            raise self.error(f"expected {name!r}, found {s!r}", n)
        return n

    def integer(self, what: str, low: int = 0, high: int | None = None) -> int:
        n, s = self.next(what)
        try:
            v = int(s)
        except ValueError:
            raise self.error(f"{what} must be an integer, found {s!r}", n) from None
        if v < low or (high is not None and v > high):
            bound = f"{low}..{high}" if high is not None else f">= {low}"
            raise self.error(f"{what} must be {bound}, found {v}", n)
        return v


def _norm(label: str) -> str:
    return " ".join(label.lower().rstrip(":").split())


def _penalties(lines: _Lines, n: int) -> tuple[tuple[float, ...], ...]:
    head_line, head = lines.next("'Confusion penality matrix'")
    if _norm(head) not in ("confusion penality matrix", "confusion penalty matrix"):
        raise lines.error(f"expected 'Confusion penality matrix', found {head!r}", head_line)
    rows = []
    for r in range(n):
        line, s = lines.next(f"row {r} of the confusion penalty matrix")
        try:
            row = tuple(float(x) for x in s.split())
        except ValueError:
            raise lines.error(f"row {r} of the confusion penalty matrix must be {n} numbers, "
                              f"found {s!r}", line) from None
        if len(row) != n:
            raise lines.error(f"row {r} of the confusion penalty matrix has {len(row)} "
                              f"numbers, expected {n} (one per region)", line)
        rows.append(row)
    return tuple(rows)


def _frames(lines: _Lines, count: int, num_frames: int) -> tuple[LabelledFrame, ...]:
    out: list[LabelledFrame] = []
    seen: dict[int, int] = {}
    for _ in range(count):
        line = lines.label("Frame number:")
        frame = lines.integer("the frame number", 0, max(num_frames - 1, 0))
        if frame in seen:
            raise lines.error(f"frame {frame} is labelled twice (first at line "
                              f"{seen[frame]})", line)
        seen[frame] = line
        lines.label("File name:")
        gt_file = _file_name(lines, "the ground-truth file name")
        input_file = None
        nxt = lines.peek()
        if nxt is not None and _norm(nxt[1]) == "input file name":
            lines.next("'Input file name:'")
            input_file = _file_name(lines, "the input file name")
        out.append(LabelledFrame(frame, gt_file, input_file, line))
    rest = lines.peek()
    if rest is not None:
        raise lines.error(f"unexpected line {rest[1]!r} after the {count} labelled frames "
                          "the file announces", rest[0])
    return tuple(out)


def _file_name(lines: _Lines, what: str) -> str:
    n, s = lines.next(what)
    if "/" in s or "\\" in s or s in (".", ".."):
        raise lines.error(f"{what} must be a plain file name in GroundTruth/, found {s!r}", n)
    return s


def parse_def(text: str, file: object | None = None) -> DefFile:
    """Parse Def.dat ``text``; IvosError naming ``file`` and the line for anything that is
    not the format above (wrong label, non-integer or out-of-range number, duplicate
    region code or labelled frame, wrong matrix size, missing or extra lines)."""
    lines = _Lines(text, file)
    n0, head = lines.next("the header line")
    if not _norm(head).startswith("ground truth definition file"):
        raise lines.error(f"not an FBMS ground-truth definition file: the first line is "
                          f"{head!r}, expected {HEADER!r}", n0)
    lines.label("Total number of regions:")
    n = lines.integer("the number of regions", 1, MAX_REGIONS)
    regions: list[int] = []
    first: dict[int, int] = {}
    for k in range(n):
        ln, s = lines.next(f"'Scale of region {k}:'")
        m = _REGION.match(_norm(s))
        if m is None or int(m.group(1)) != k:
            raise lines.error(f"expected 'Scale of region {k}:', found {s!r}", ln)
        vline = lines.peek()
        code = lines.integer(f"the code of region {k}", 0, 0xFFFFFF)
        if code in first:
            raise lines.error(f"region {k} has the code {code} of region {first[code]}",
                              vline[0] if vline else None)
        first[code] = k
        regions.append(code)
    penalties = _penalties(lines, n)
    lines.label("Total number of frames in this shot:")
    num_frames = lines.integer("the number of frames", 1)
    lines.label("Total number of labeled frames for this shot:")
    count = lines.integer("the number of labelled frames", 0, num_frames)
    return DefFile(tuple(regions), penalties, num_frames, _frames(lines, count, num_frames))


def read_def(path: str | AnyPath) -> DefFile:
    """Read and parse a Def.dat file (InputUnreadable when it cannot be read as text)."""
    path = as_path(path)
    try:
        text = path.read_text(encoding="latin-1")
    except OSError as exc:
        raise InputUnreadable(f"cannot read: {exc.strerror or exc}", file=path) from None
    return parse_def(text, path)


def _number(v: float) -> str:
    return str(int(v)) if float(v).is_integer() else repr(float(v))


def default_penalties(n: int) -> tuple[tuple[float, ...], ...]:
    """The confusion penalty matrix of ``n`` regions: 0 on the diagonal, 1 elsewhere."""
    return tuple(tuple(0.0 if i == j else 1.0 for j in range(n)) for i in range(n))


def render_def(d: DefFile) -> str:
    """The Def.dat text of ``d`` (the layout the FBMS files use; :func:`parse_def` reads
    it back equal)."""
    n = len(d.regions)
    if not 1 <= n <= MAX_REGIONS or len(d.penalties) != n or any(len(r) != n
                                                                 for r in d.penalties):
        raise IvosError(f"a Def.dat needs 1..{MAX_REGIONS} regions and an N x N penalty "
                        f"matrix, got {n} regions")
    out = [HEADER, "", "Total number of regions:", str(n)]
    for k, code in enumerate(d.regions):
        out += [f"Scale of region {k}:", str(code)]
    out += ["", "Confusion penality matrix"]
    out += [" ".join(_number(v) for v in row) for row in d.penalties]
    out += ["", "Total number of frames in this shot:", str(d.num_frames),
            "Total number of labeled frames for this shot:", str(len(d.frames))]
    for f in d.frames:
        out += ["Frame number:", str(f.frame), "File name:", f.gt_file]
        if f.input_file is not None:
            out += ["Input file name:", f.input_file]
    return "\n".join(out) + "\n"
