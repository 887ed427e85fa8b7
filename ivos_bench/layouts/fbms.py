"""The FBMS-59 layout (Freiburg-Berkeley Motion Segmentation, docs/data-layout.md §4).

``Trainingset/<seq>/`` and ``Testset/<seq>/`` (any case), each sequence folder holding its
frames (``<seq>_<number>.jpg``; sorted by name with numbers compared as numbers) and
``GroundTruth/`` with ``<seq>Def.dat`` (:mod:`ivos_bench.layouts.fbms_def`) and one
PGM/PPM per labelled frame. Sequence id = ``<seq>`` (unique over both sets), setting
``video``, group ``Trainingset``/``Testset``, split ``training``/``test``. A labelled
frame is the frame whose file stem is the Def.dat's ``Input file name`` stem (the
distributed JPEGs replace the original PPM frames), else the Def.dat's 0-based ``Frame
number``. Region k >= 1 of the Def.dat is object id k; region 0 is the background.
FBMS states no frame rate: :data:`FBMS_FPS` is used.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.layouts.base import LoadedDataset, SequenceSource, natural_key, subdirs
from ivos_bench.layouts.fbms_def import DefFile, read_def
from ivos_bench.layouts.raw import FRAME_EXTENSIONS as RAW_FRAME_EXTENSIONS
from ivos_bench.storage import AnyPath, as_path

FBMS_FPS = 30.0
GT_DIR = "GroundTruth"
#: Set folder (lower case) -> (group, split).
SETS = {"trainingset": ("Trainingset", "training"), "testset": ("Testset", "test")}
#: Frame files of a sequence folder: the project's frame types and the PPM frames of the
#: original release (the Def.dat's ``Input file name`` is a ``.ppm``).
FRAME_EXTENSIONS = (*RAW_FRAME_EXTENSIONS, ".ppm")
#: ``SequenceSource.mask_kind`` of FBMS ground truth (region codes, ``fbms_regions``).
MASK_KIND = "fbms"


@dataclass(frozen=True)
class Issue:
    """Something wrong in one sequence: ``severity`` error|warning, a stable ``code``,
    the ``message``, the ``file`` and ``line`` it is in (line None: the whole file)."""

    severity: str
    code: str
    message: str
    file: AnyPath
    line: int | None = None

    def text(self) -> str:
        where = f"{self.file}:{self.line}" if self.line is not None else str(self.file)
        return f"{where}: {self.message}"


def set_folders(root: AnyPath) -> list[tuple[AnyPath, str, str]]:
    """(folder, group, split) of the set folders of ``root``, training first."""
    found = {d.name.lower(): d for d in subdirs(root) if d.name.lower() in SETS}
    return [(found[k], *SETS[k]) for k in SETS if k in found]


def is_fbms_root(root: AnyPath) -> bool:
    """True when ``root`` has FBMS's ``Trainingset/`` or ``Testset/`` (any case)."""
    return bool(set_folders(root))


def def_file(seq_dir: AnyPath) -> AnyPath | None:
    """The sequence's ``GroundTruth/<seq>Def.dat``, else the only ``*Def.dat`` there (None
    when there is none; IvosError when there are several and none is named for it)."""
    gt = seq_dir / GT_DIR
    named = gt / f"{seq_dir.name}Def.dat"
    if named.is_file():
        return named
    cands = sorted(p for p in gt.glob("*Def.dat") if p.is_file()) if gt.is_dir() else []
    if len(cands) > 1:
        raise IvosError(f"several *Def.dat files and none named {named.name}", file=gt)
    return cands[0] if cands else None


def sequence_frames(seq_dir: AnyPath) -> tuple[list[AnyPath], list[int]]:
    """The frames of a sequence folder (:data:`FRAME_EXTENSIONS`) and their byte sizes, in
    natural name order; two frames of one stem (``x.jpg`` and ``x.ppm``) are an IvosError."""
    entries = sorted(((p, p.stat().st_size) for p in seq_dir.iterdir()
                      if not p.name.startswith(".") and p.suffix.lower() in FRAME_EXTENSIONS
                      and p.is_file()), key=lambda e: natural_key(e[0].name))
    stems: dict[str, AnyPath] = {}
    for p, _ in entries:
        if p.stem in stems:
            raise IvosError(f"two frames named {p.stem!r}: {stems[p.stem].name} and {p.name}",
                            file=seq_dir)
        stems[p.stem] = p
    return [p for p, _ in entries], [n for _, n in entries]


def labelled_frames(d: DefFile, def_path: AnyPath, frames: list[AnyPath]
                    ) -> tuple[dict[int, AnyPath], list[Issue]]:
    """Frame index -> ground-truth file of every labelled frame of ``d``, and the issues
    found (errors: a missing ground-truth file, a frame number past the frames, two
    entries on one frame; warnings: a frame count or input file that disagrees with the
    folder). Entries with an error are left out."""
    by_stem = {p.stem: i for i, p in enumerate(frames)}
    out: dict[int, AnyPath] = {}
    issues: list[Issue] = []

    def issue(severity: str, code: str, message: str, line: int | None) -> None:
        issues.append(Issue(severity, code, message, def_path, line))

    if d.num_frames != len(frames):
        issue("warning", "frame-count", f"says the shot has {d.num_frames} frames, the folder "
              f"{def_path.parent.parent.name}/ has {len(frames)}", None)
    for lf in d.frames:
        gt = def_path.parent / lf.gt_file
        if not gt.is_file():
            issue("error", "missing-gt", f"frame {lf.frame}: ground-truth file {lf.gt_file!r} "
                  f"does not exist in {GT_DIR}/", lf.line)
            continue
        index = by_stem.get(Path(lf.input_file).stem) if lf.input_file else None
        if index is None:
            if lf.input_file:
                issue("warning", "input-file", f"input file {lf.input_file!r} is not in the "
                      f"sequence folder: frame number {lf.frame} is used", lf.line)
            if lf.frame >= len(frames):
                issue("error", "frame-number", f"frame number {lf.frame} but the sequence "
                      f"folder has {len(frames)} frames", lf.line)
                continue
            index = lf.frame
        elif index != lf.frame:
            issue("warning", "frame-offset", f"frame number {lf.frame} but input file "
                  f"{lf.input_file!r} is frame {index} of the folder: the input file is used",
                  lf.line)
        if index in out:
            issue("error", "frame-twice", f"frame {frames[index].name} is labelled twice",
                  lf.line)
            continue
        out[index] = gt
    return out, issues


def read_sequence(seq_dir: AnyPath, group: str, split: str
                  ) -> tuple[SequenceSource, DefFile | None, list[Issue]]:
    """One sequence folder: its source (masks of the labelled frames), its Def.dat (None:
    no ground truth) and the issues found. Raises IvosError (file, line) for a Def.dat
    that does not parse."""
    frames, sizes = sequence_frames(seq_dir)
    path = def_file(seq_dir)
    d: DefFile | None = None
    masks: dict[int, AnyPath] = {}
    issues: list[Issue] = []
    if path is None:
        issues.append(Issue("warning", "no-def", f"no {GT_DIR}/{seq_dir.name}Def.dat: the "
                            "sequence has no ground truth", seq_dir))
    else:
        d = read_def(path)
        masks, issues = labelled_frames(d, path, frames)
    if not frames:
        issues.append(Issue("error", "no-frames", "no frames (.jpg/.jpeg/.png/.ppm) in the "
                            "sequence folder", seq_dir))
    source = SequenceSource(
        sequence_id=seq_dir.name, setting="video", folder=seq_dir, frames=frames,
        frame_bytes=sizes, fps=FBMS_FPS, group=group, mask_files=masks, mask_kind=MASK_KIND,
        meta_files=[path] if path is not None else [],
        extra={"split": split, "fbms_regions": list(d.regions) if d else [],
               "def_file": path})
    return source, d, issues


def sequence_folders(root: AnyPath) -> list[tuple[AnyPath, str, str]]:
    """(sequence folder, group, split) of every sequence, set by set, by name."""
    return [(s, group, split) for folder, group, split in set_folders(root)
            for s in subdirs(folder)]


def load_fbms(root: str | AnyPath) -> LoadedDataset:
    """Read an FBMS dataset's structure (folders and the Def.dat files). The first error
    of a sequence is raised as IvosError naming the Def.dat and its line; warnings are
    returned located."""
    root = as_path(root)
    if not is_fbms_root(root):
        raise InputUnreadable("not an FBMS folder: no Trainingset/ or Testset/", file=root)
    seqs: list[SequenceSource] = []
    warnings: list[str] = []
    where: dict[str, AnyPath] = {}
    for seq_dir, group, split in sequence_folders(root):
        if seq_dir.name in where:
            raise IvosError(f"sequence {seq_dir.name!r} is also in {where[seq_dir.name]}",
                            file=seq_dir)
        where[seq_dir.name] = seq_dir
        source, _, issues = read_sequence(seq_dir, group, split)
        for i in issues:
            if i.severity == "error":
                raise IvosError(i.message, file=i.file, line=i.line)
            warnings.append(i.text())
        seqs.append(source)
    if not seqs:
        raise InputUnreadable("no sequences in Trainingset/ or Testset/", file=root)
    seqs.sort(key=lambda s: s.sequence_id)
    return LoadedDataset(layout="fbms", name=root.name, root=root, sequences=seqs,
                         warnings=warnings)
