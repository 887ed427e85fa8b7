"""The synthetic IVOS world: teaching videos, manipulation tasks (human and KUKA robot)
and DAVIS-style training videos, written in the real on-disk layouts with exact ground
truth (docs/data-layout.md; contract in docs/ARCHITECTURE.md).

Public API: :func:`generate`, :data:`PRESETS` / :class:`Preset`, :data:`STYLES` /
:class:`WorldStyle` / :func:`get_style` (appearance; docs/data-layout.md section 5), and
for in-memory use ``ivos_bench.synth.scenes.render_teaching/render_task/render_davis``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

from ivos_bench.atomic import atomic_dir
from ivos_bench.errors import IvosError
from ivos_bench.synth.presets import PRESETS, Preset, get_preset
from ivos_bench.synth.styles import STYLES, WorldStyle, get_style
from ivos_bench.synth.writers import WORLD_VERSION
from ivos_bench.vocab import LAYOUTS, VIA_FORMATS, VIA_VERSIONS

__all__ = ["PRESETS", "STYLES", "WORLD_VERSION", "Preset", "SynthResult", "WorldStyle",
           "generate", "get_style"]


@dataclass(frozen=True)
class SynthResult:
    """What :func:`generate` wrote: counts and wall time (seconds)."""

    path: Path
    preset: str
    seed: int
    layout: str
    sequences: int
    frames: int
    annotated_frames: int
    regions: int
    seconds: float
    style: str = "standard"


def generate(out: str | Path, preset: str | Preset = "small", seed: int = 0, layout: str = "raw",
             via_version: int = 2, via_format: str = "json", force: bool = False,
             progress: bool | None = None,
             style: str | WorldStyle = "standard") -> SynthResult:
    """Write the world of ``preset`` and ``seed`` to folder ``out`` in ``layout`` (``raw``,
    ``release``, ``davis`` or ``fbms``); raw annotations as VIA ``via_version`` (1, 2, 3) in
    ``via_format`` (``json`` or ``csv``). Same arguments -> same bytes. ``out`` that exists
    and is not empty is refused unless ``force``; a failed run leaves ``out`` untouched.
    ``progress``: show a bar on stderr (None: when stderr is a terminal). ``style``: a
    world style (name in :data:`STYLES` or a :class:`WorldStyle`), the appearance ranges
    each sequence draws from; ``standard`` is the generator's old output, byte for byte."""
    from ivos_bench.synth.writers import WRITERS

    try:
        p = preset if isinstance(preset, Preset) else get_preset(preset)
    except KeyError as exc:
        raise IvosError(str(exc.args[0])) from None
    try:
        st = style if isinstance(style, WorldStyle) else get_style(style)
    except KeyError as exc:
        raise IvosError(str(exc.args[0])) from None
    if layout not in LAYOUTS:
        raise IvosError(f"unknown layout {layout!r} (use {', '.join(LAYOUTS)})")
    if via_version not in VIA_VERSIONS or via_format not in VIA_FORMATS:
        raise IvosError(f"cannot write VIA version {via_version} as {via_format!r} (versions "
                        f"{', '.join(map(str, VIA_VERSIONS))}; formats {', '.join(VIA_FORMATS)})")
    t0 = time.perf_counter()
    with atomic_dir(out, force=force) as tmp:
        if layout == "raw":
            counts = WRITERS["raw"](tmp, p, seed, via_version, via_format, progress, st)
        else:
            counts = WRITERS[layout](tmp, p, seed, progress, st)
    return SynthResult(Path(out), p.name, seed, layout, counts.sequences, counts.frames,
                       counts.annotated_frames, counts.regions, time.perf_counter() - t0,
                       st.name)
