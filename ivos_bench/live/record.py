"""Record a live teaching session into the IVOS raw layout, pre-annotated by a segmenter.

:class:`SessionRecorder` writes one teaching session
``ROOT/teaching/<category>/<instance>/<transformation>/<illumination>/`` of an IVOS raw
dataset (docs/data-layout.md, docs/live-recording.md): every frame as a JPEG as it
arrives, and at :meth:`~SessionRecorder.close` its ``session.json`` and a VIA 2 project
``annotations.json`` holding the segmenter's masks as polygons (role ``object``, the
session's category and instance), for a curator to correct in VIA before
``ivos-bench index`` reads it like any other session.

Decisions:

* Atomic: the session is built in a hidden staging sibling
  (``.<illumination>.<random>.partial``, :func:`ivos_bench.atomic.atomic_dir`) and moved
  into place at close, after every file is fsynced. A killed process leaves at most that
  staging folder, which holds no ``session.json`` and so is no session to the loaders;
  the dataset never holds half a session. ``force`` replaces an existing session only
  once the new one is complete.
* ``close(interrupted=True)`` (also what an exception in a ``with`` block does) keeps
  the frames recorded so far as a complete session marked ``"interrupted": true`` in
  ``session.json`` (a teaching demonstration stopped with Ctrl-C is still data); a
  recorder with no frame publishes nothing (and an old session under ``force`` stays).
* Masks -> regions (:func:`mask_polygons`): one polygon region per 8-connected component
  of the mask, traced along pixel edges by :func:`ivos_bench.synth.raster.mask_polygon`,
  so the regions rasterize (pixel-centre rule) back to exactly the mask less its specks
  and small holes. One polygon per component is what VIA users edit best (one piece, one
  outline to drag); a larger hole stays in its component's polygon, joined by a
  zero-width bridge. Components of fewer than :data:`MIN_COMPONENT_PIXELS` pixels are
  specks and dropped, and holes of fewer pixels filled (a ragged edge would give dozens
  of bridges: hard to edit, slow to trace); an empty mask gives no region (the index
  counts only frames with regions as annotated).
* The VIA project lists every frame (a curator can add regions to any frame) and
  defines the IVOS attributes with this session's category and instance as defaults.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import json
import re
from pathlib import Path
from types import TracebackType
from typing import Any

import cv2
import numpy as np

from ivos_bench.annotations import Region, Shape, ShapeKind, ViaFile, ViaProject, render_via
from ivos_bench.annotations import schema as sch
from ivos_bench.atomic import atomic_dir, write_text
from ivos_bench.errors import IvosError
from ivos_bench.layouts.raw import DATASET_FILE, FRAMES_DIR, SESSION_FILE, is_raw_root
from ivos_bench.synth.background import encode_jpeg
from ivos_bench.synth.raster import mask_polygon
from ivos_bench.vocab import ILLUMINATIONS, TRANSFORMATIONS

#: JPEG quality of the recorded frames (OpenCV's libjpeg scale, 0-100).
JPEG_QUALITY = 90
#: Mask components (8-connected) with fewer pixels than this are specks: no region;
#: holes (4-connected) with fewer pixels are filled.
MIN_COMPONENT_PIXELS = 16
#: ``recorded_by`` of the sessions written here.
RECORDED_BY = "ivos-bench live"
ANNOTATION_FILE = "annotations.json"
_NAME = re.compile(r"[a-z0-9][a-z0-9_-]*")


class _Discard(Exception):
    """Thrown into the staging context to drop the staging folder."""


def _fill_small_holes(crop: np.ndarray, min_pixels: int) -> None:
    """Fill, in place, the holes of a bool mask whose border row and column are
    background: the 4-connected background pieces, other than the one touching the
    border, of fewer than ``min_pixels`` pixels."""
    n, labels, stats, _ = cv2.connectedComponentsWithStats((~crop).view(np.uint8),
                                                           connectivity=4)
    outside = int(labels[0, 0])
    small = [j for j in range(1, n) if j != outside and stats[j, cv2.CC_STAT_AREA] < min_pixels]
    if small:
        crop[np.isin(labels, small)] = True


def mask_polygons(mask: np.ndarray, min_pixels: int = MIN_COMPONENT_PIXELS) -> list[np.ndarray]:
    """Polygons of a bool (H, W) mask: one per 8-connected component of at least
    ``min_pixels`` pixels, each an int64 (N, 2) x/y array of pixel-corner vertices
    (pixel (r, c) covers [c, c+1) x [r, r+1)) whose pixel-centre rasterization is exactly
    that component with its holes (4-connected) of fewer than ``min_pixels`` pixels
    filled; larger holes stay, joined to the outline by zero-width bridges. Components
    come in OpenCV's label order (deterministic). An empty mask gives ``[]``; IvosError
    for a mask that is not 2-D."""
    m = np.asarray(mask, dtype=bool)
    if m.ndim != 2:
        raise IvosError(f"a mask must be 2-D (H, W), not of shape {m.shape}")
    if not m.any():
        return []
    n, labels, stats, _ = cv2.connectedComponentsWithStats(m.view(np.uint8), connectivity=8)
    out: list[np.ndarray] = []
    for k in range(1, n):
        x, y, w, h, area = (int(v) for v in stats[k])
        if area < min_pixels:
            continue
        crop = np.pad(labels[y:y + h, x:x + w] == k, 1)
        if min_pixels > 1:
            _fill_small_holes(crop, min_pixels)
        poly = mask_polygon(crop)
        if poly is None:  # pragma: no cover - a component has pixels
            continue
        out.append(np.asarray(poly, dtype=np.int64) + np.array([x - 1, y - 1]))
    return out


def _check_name(what: str, value: object) -> str:
    if not isinstance(value, str) or not _NAME.fullmatch(value):
        raise IvosError(f"{what} must be a lower-case name of letters, digits, '_' and '-' "
                        f"(e.g. bottle1), not {value!r}")
    return value


def _check_choice(what: str, value: object, choices: tuple[str, ...]) -> str:
    if value not in choices:
        raise IvosError(f"unknown {what} {value!r} (one of {', '.join(choices)})")
    assert isinstance(value, str)
    return value


def _json(obj: Any) -> str:
    return json.dumps(obj, indent=2, ensure_ascii=False) + "\n"


class SessionRecorder:
    """Records one teaching session into the IVOS raw dataset ``root``.

    ``root`` is created with a ``dataset.json`` (name: the folder's name) when it does not
    exist or is an empty folder; an existing root must be a raw dataset. The session folder
    ``root/teaching/<category>/<instance>/<transformation>/<illumination>`` must not exist
    unless ``force`` (then it is replaced at :meth:`close`). ``category`` None: the instance
    name without its trailing digits (``bottle2`` -> ``bottle``). ``fps`` in frames/s,
    ``width``/``height`` in pixels. Bad names, values or roots raise IvosError.
    Use from one thread; a context manager that closes on exit (``interrupted=True`` when
    the block raises).
    """

    def __init__(self, root: Path, *, instance: str, category: str | None = None,
                 transformation: str = "translation", illumination: str = "indoor",
                 fps: float, width: int, height: int, force: bool = False) -> None:
        _check_name("instance", instance)
        if category is None:
            derived = sch.category_of(instance)
            if derived == instance:
                raise IvosError(f"cannot derive a category from instance {instance!r}: an "
                                "instance is a category and digits (e.g. bottle1); give the "
                                "category")
            category = derived
        _check_name("category", category)
        _check_choice("transformation", transformation, TRANSFORMATIONS)
        _check_choice("illumination", illumination, ILLUMINATIONS)
        if isinstance(fps, bool) or not isinstance(fps, int | float) or not 0 < fps < float("inf"):
            raise IvosError(f"fps must be a positive number, not {fps!r}")
        for what, v in (("width", width), ("height", height)):
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v <= 0:
                raise IvosError(f"{what} must be a positive integer, not {v!r}")
        self.root = Path(root)
        self.instance, self.category = instance, category
        self.transformation, self.illumination = transformation, illumination
        self.fps, self.width, self.height = float(fps), int(width), int(height)
        self._dir = (self.root / "teaching" / category / instance / transformation
                     / illumination)
        self._prepare_root()
        if (self._dir.exists() or self._dir.is_symlink()) and not force:
            raise IvosError("the session exists already (use --force to replace it)",
                            file=self._dir)
        self._started = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
        self._frame_sizes: list[int] = []
        self._polygons: dict[int, list[np.ndarray]] = {}
        self._closed = False
        self._force = force
        self._made = [p for p in (self._dir.parent, *self._dir.parent.parents)
                      if p.is_relative_to(self.root) and p != self.root and not p.exists()]
        self._stage_cm = atomic_dir(self._dir, force=force)
        self._stage = self._stage_cm.__enter__()
        (self._stage / FRAMES_DIR).mkdir()

    def _prepare_root(self) -> None:
        root = self.root
        if root.exists() and not root.is_dir():
            raise IvosError("exists and is not a folder", file=root)
        if root.is_dir() and any(root.iterdir()):
            if not is_raw_root(root):
                raise IvosError(f"not an IVOS raw dataset (no {DATASET_FILE} with "
                                '"layout": "ivos-raw"); record into a new or empty folder '
                                "or a raw dataset", file=root)
            return
        name = root.resolve().name or "ivos-live"
        write_text(root / DATASET_FILE, _json({
            "layout": "ivos-raw", "layout_version": 1, "name": name,
            "description": f"teaching sessions recorded with {RECORDED_BY}",
            "fps": self.fps}))

    @property
    def session_dir(self) -> Path:
        """The session folder (it exists once :meth:`close` has published it)."""
        return self._dir

    @property
    def num_frames(self) -> int:
        """Frames recorded so far."""
        return len(self._frame_sizes)

    def _check_open(self) -> None:
        if self._closed:
            raise IvosError("the recorder is closed", file=self._dir)

    def add_frame(self, rgb: np.ndarray) -> int:
        """Write the uint8 (height, width, 3) RGB frame as the next JPEG
        (``frames/000000.jpg``, ...; quality :data:`JPEG_QUALITY`) and return its frame
        index (0-based). IvosError for another shape or dtype, or a closed recorder."""
        self._check_open()
        a = np.asarray(rgb)
        if a.dtype != np.uint8 or a.shape != (self.height, self.width, 3):
            raise IvosError(f"a frame must be uint8 ({self.height}, {self.width}, 3) RGB, not "
                            f"{a.dtype} {a.shape}")
        data = encode_jpeg(a, JPEG_QUALITY)
        index = len(self._frame_sizes)
        path = self._stage / FRAMES_DIR / f"{index:06d}.jpg"
        try:
            path.write_bytes(data)
        except BaseException:
            path.unlink(missing_ok=True)
            raise
        self._frame_sizes.append(len(data))
        return index

    def add_mask(self, frame_index: int, mask: np.ndarray) -> None:
        """Set the segmenter's foreground of recorded frame ``frame_index``: a bool
        (height, width) mask (integers: nonzero is foreground), stored as polygon regions
        (:func:`mask_polygons`: specks dropped, an empty mask gives none). A frame's later
        mask replaces its earlier one. IvosError for an unrecorded frame, another shape,
        a float mask, or a closed recorder."""
        self._check_open()
        if isinstance(frame_index, bool) or not isinstance(frame_index, int | np.integer) \
                or not 0 <= frame_index < len(self._frame_sizes):
            raise IvosError(f"no recorded frame {frame_index!r} ({len(self._frame_sizes)} "
                            "recorded)")
        m = np.asarray(mask)
        if m.shape != (self.height, self.width) or not (
                m.dtype == np.bool_ or np.issubdtype(m.dtype, np.integer)):
            raise IvosError(f"a mask must be bool ({self.height}, {self.width}), not "
                            f"{m.dtype} {m.shape}")
        polys = mask_polygons(m != 0)
        if polys:
            self._polygons[int(frame_index)] = polys
        else:
            self._polygons.pop(int(frame_index), None)

    def _project(self) -> ViaProject:
        names = [f"{i:06d}.jpg" for i in range(len(self._frame_sizes))]
        files = [ViaFile(n, s) for n, s in zip(names, self._frame_sizes, strict=True)]
        regions = [Region(names[fi], Shape(ShapeKind.POLYGON, p.astype(np.float64)), k, {},
                          self.category, self.instance, "object")
                   for fi in sorted(self._polygons)
                   for k, p in enumerate(self._polygons[fi])]
        cats = {c: "" for c in (*sch.CATEGORIES, self.category)}
        defs = [sch.AttributeDef("category", "region", "dropdown", "object category", cats,
                                 (self.category,)),
                sch.AttributeDef("instance", "region", "text",
                                 "instance name: category + digits, e.g. bottle2 (may be "
                                 "empty for humans)", {}, (self.instance,)),
                *[d for d in sch.ivos_attribute_defs() if d.name == "role"]]
        return ViaProject(version=2, variant="project", files=files, regions=regions,
                          attribute_schema=sch.via2_attributes(defs))

    def _session_meta(self, interrupted: bool) -> dict[str, Any]:
        meta: dict[str, Any] = {
            "kind": "teaching", "category": self.category, "instance": self.instance,
            "transformation": self.transformation, "illumination": self.illumination,
            "fps": self.fps, "width": self.width, "height": self.height,
            "num_frames": len(self._frame_sizes), "recorded_by": RECORDED_BY,
            "recorded_at": self._started, "pre_annotated": bool(self._polygons),
            "pre_annotated_frames": len(self._polygons)}
        if interrupted:
            meta["interrupted"] = True
        return meta

    def close(self, *, interrupted: bool = False) -> Path:
        """Publish the session: write ``annotations.json`` and ``session.json`` into the
        staging folder and move it to :attr:`session_dir` (atomically; an old session is
        replaced under ``force``). ``interrupted``: the recording was cut short; what was
        recorded is kept, marked ``"interrupted": true``. With no frame recorded nothing is
        published. Returns :attr:`session_dir`; closing again does nothing. On an error
        the staging folder is removed and the dataset is left as it was; without
        ``force``, a session another recorder published meanwhile is kept and this one
        discarded (IvosError)."""
        if self._closed:
            return self._dir
        self._closed = True
        cm = self._stage_cm
        if not self._frame_sizes:
            self._discard()
            return self._dir
        if not self._force and (self._dir.exists() or self._dir.is_symlink()):
            self._discard()
            raise IvosError("another recording made this session meanwhile; this one is "
                            "discarded (use --force to replace it)", file=self._dir)
        try:
            (self._stage / ANNOTATION_FILE).write_text(
                render_via(self._project(), 2, "json"), encoding="utf-8")
            (self._stage / SESSION_FILE).write_text(_json(self._session_meta(interrupted)),
                                                    encoding="utf-8")
        except BaseException as exc:
            cm.__exit__(type(exc), exc, exc.__traceback__)
            raise
        cm.__exit__(None, None, None)
        return self._dir

    def _discard(self) -> None:
        """Remove the staging folder and the (empty) folders made for the session."""
        self._stage_cm.__exit__(_Discard, _Discard(), None)
        for folder in self._made:  # innermost first
            try:
                folder.rmdir()
            except OSError:  # not empty (another session), or gone
                break

    def __enter__(self) -> SessionRecorder:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close(interrupted=exc_type is not None)

    def __del__(self) -> None:  # a recorder dropped unclosed: remove its staging folder
        if not getattr(self, "_closed", True):
            self._closed = True
            with contextlib.suppress(Exception):  # best effort at interpreter shutdown
                self._discard()


__all__ = ["JPEG_QUALITY", "MIN_COMPONENT_PIXELS", "RECORDED_BY", "SessionRecorder",
           "mask_polygons"]
