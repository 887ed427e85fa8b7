"""The end-to-end demo: synthetic world -> index -> runs -> scores -> leaderboard -> rerun.

Everything here calls the public library; ``ivos-bench demo`` is a thin wrapper. The
world is generated once per seed into the demo folder and reused; every later stage is
rebuilt on each call so what the demo prints always comes from this call's runs.
"""

from __future__ import annotations

import logging
import os
import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from ivos_bench.atomic import write_bytes

_log = logging.getLogger(__name__)

#: Segmenters the demo runs under ``hri``, with the names their leaderboard rows get.
DEMO_SEGMENTERS: tuple[tuple[str, str], ...] = (
    ("all-foreground", "All-foreground"),
    ("motion", "Motion (DIS flow)"),
    ("baseline", "Baseline"),
    ("motadapt-continuous", "MotAdapt-1"),
    ("motadapt-discrete", "MotAdapt-2"),
)
#: The paper's IVOS table reports these splits.
PAPER_SPLITS = ("scale", "rotation", "tasks")
#: Demo rows compared with the paper's reported entries (segmenter -> reported entry file stem).
PAPER_ROWS = {"baseline": "reported--ivos--hri--baseline",
              "motadapt-continuous": "reported--ivos--hri--motadapt-1",
              "motadapt-discrete": "reported--ivos--hri--motadapt-2"}
#: The segmenter whose run keeps pseudo-labels and goes into the rerun recording.
RECORDED = "motadapt-discrete"


def default_demo_dir() -> Path:
    """``$IVOS_BENCH_CACHE`` or ``~/.cache/ivos-bench/demo``."""
    env = os.environ.get("IVOS_BENCH_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "ivos-bench" / "demo"


def shipped_leaderboard_dir() -> Path:
    """The shipped leaderboard entries (the paper's reported entries among them):
    :func:`ivos_bench.leaderboard.folders.shipped_leaderboard_dir`."""
    from ivos_bench.leaderboard.folders import shipped_leaderboard_dir as shipped

    return shipped()


@dataclass
class DemoResult:
    """Where the demo wrote what, and the mIoU (percent) per segmenter and split."""

    base: Path
    world: Path
    index: Path
    runs: dict[str, Path] = field(default_factory=dict)
    miou: dict[str, dict[str, float]] = field(default_factory=dict)
    leaderboard_pages: list[Path] = field(default_factory=list)
    recording: Path | None = None
    seconds: float = 0.0


def _generator_of(world: Path) -> tuple[str, int, int] | None:
    """(preset, seed, world version) that made the synthetic world in ``world`` (version 1:
    the generator before it recorded one), None when there is none (or its dataset.json
    does not say)."""
    from ivos_bench.errors import IvosError
    from ivos_bench.layouts.raw import read_dataset_meta

    if not (world / "dataset.json").is_file():
        return None
    try:
        gen = read_dataset_meta(world)["generator"]
        return str(gen["preset"]), int(gen["seed"]), int(gen.get("world_version", 1))
    except (IvosError, KeyError, TypeError, ValueError):
        return None


def _world(base: Path, preset: str, seed: int, regenerate: bool,
           log: Callable[[str], None]) -> Path:
    from ivos_bench.synth import WORLD_VERSION, generate

    world = base / "world"
    made_by = _generator_of(world)
    if made_by == (preset, seed, WORLD_VERSION) and not regenerate:
        log(f"world: {world} (cached; --regenerate to rebuild)")
        return world
    if made_by is not None and made_by[:2] != (preset, seed):
        log(f"world: {world} holds preset {made_by[0]} seed {made_by[1]}; regenerating it "
            f"as preset {preset} seed {seed}")
    elif made_by is not None and made_by[2] != WORLD_VERSION:
        log(f"world: {world} was drawn by another version of the generator (world version "
            f"{made_by[2]}, now {WORLD_VERSION}); regenerating it")
    r = generate(world, preset, seed, "raw", force=True)
    log(f"world: {world}: {r.sequences} sequences, {r.frames} frames, {r.annotated_frames} "
        f"annotated, {r.regions} regions in {r.seconds:.1f} s")
    return world


def _paper_miou(stem: str) -> dict[str, float]:
    from ivos_bench.leaderboard.schema import read_entry

    path = shipped_leaderboard_dir() / f"{stem}.json"
    if not path.is_file():
        return {}
    scores = read_entry(path).scores
    return {s: float(scores[s]["mIoU"]) for s in PAPER_SPLITS if "mIoU" in scores.get(s, {})}


def format_miou_table(miou: dict[str, dict[str, float]]) -> str:
    """The demo's mIoU table (percent) per segmenter and split, beside the paper's numbers."""

    def cells(values: dict[str, float]) -> str:
        return "".join(f"{values[s]:>10.1f}" if s in values else f"{'':>10}" for s in PAPER_SPLITS)

    splits = "".join(f"{s:>10}" for s in PAPER_SPLITS)
    lines = [f"{'':<22}{'this world':>30}  |{'paper (IVOS)':>30}",
             f"{'segmenter':<22}{splits}  |{splits}"]
    lines.append("-" * len(lines[-1]))
    for spec, _ in DEMO_SEGMENTERS:
        if spec in miou:
            paper = _paper_miou(PAPER_ROWS[spec]) if spec in PAPER_ROWS else {}
            lines.append(f"{spec:<22}{cells(miou[spec])}  |{cells(paper)}".rstrip())
    return "\n".join(lines)


def run_demo(base: str | Path | None = None, *, preset: str = "small", seed: int = 0,
             regenerate: bool = False,
             workers: int = 1, segmenters: tuple[str, ...] | None = None,
             log: Callable[[str], None] = _log.info) -> DemoResult:
    """Run the whole path on the ``preset`` synthetic world in ``base`` (default
    :func:`default_demo_dir` / ``<preset>-seed<seed>``) and return what it wrote.

    ``log`` receives the report's lines (default: the ``ivos_bench.demo`` logger, at
    INFO; ``ivos-bench demo`` prints them). ``segmenters`` restricts
    :data:`DEMO_SEGMENTERS` (by spec). Raises IvosError when a
    stage fails; a segmenter whose run has failed units is reported and left off the
    leaderboard.
    """
    from ivos_bench.harness import run_segmenter
    from ivos_bench.index.api import open_index
    from ivos_bench.index.build import build_index
    from ivos_bench.index.summary import format_summary, summarize
    from ivos_bench.leaderboard import add_run, render
    from ivos_bench.run_folder import RUN_JSON

    t0 = time.perf_counter()
    base = Path(base) if base is not None else default_demo_dir() / f"{preset}-seed{seed}"
    base.mkdir(parents=True, exist_ok=True)
    world = _world(base, preset, seed, regenerate, log)

    index = base / "index"
    build_index(world, index, force=True, progress=False)
    idx = open_index(index)
    log(format_summary(summarize(idx)))
    result = DemoResult(base=base, world=world, index=index)

    chosen = [(s, n) for s, n in DEMO_SEGMENTERS if segmenters is None or s in segmenters]
    for spec, _ in chosen:
        run_dir = base / "runs" / spec
        log(f"\nrun {spec} (hri) -> {run_dir}")
        t = time.perf_counter()
        run = run_segmenter(index, spec, "hri", run_dir, workers=workers, force=True, seed=seed,
                            save_pseudo_labels=spec == RECORDED, progress=False)
        if not run.ok:
            log(f"  {len(run.failures)} unit(s) failed: see {run_dir / RUN_JSON}")
            continue
        result.runs[spec] = run_dir
        table = run.per_split.set_index("Split")
        result.miou[spec] = {s: 100 * float(table.loc[s, "mIoU"])
                             for s in table.index if s != "all"}
        log("  mIoU " + ", ".join(f"{s} {v:.1f}" for s, v in result.miou[spec].items())
            + f"  ({time.perf_counter() - t:.0f} s)")

    log("\nIVOS mIoU (%) under the hri protocol, this synthetic world vs the paper's table:")
    log(format_miou_table(result.miou))

    board = base / "leaderboard"
    shutil.rmtree(board, ignore_errors=True)
    board.mkdir(parents=True)
    for entry in sorted(shipped_leaderboard_dir().glob("reported--*.json")):
        write_bytes(board / entry.name, entry.read_bytes())
    names = dict(chosen)
    for spec, run_dir in result.runs.items():
        add_run(run_dir, board, name=names[spec], index=index, warn=lambda m: log(f"  {m}"))
    result.leaderboard_pages = render(board, board / "site")
    log(f"\nleaderboard: {len(result.runs)} measured entries in {board}; page: "
        f"{result.leaderboard_pages[-1]}")

    if RECORDED in result.runs:
        from ivos_bench.viz import write_recording

        instance = _recorded_instance(result.runs[RECORDED])
        out = base / f"demo-{instance}.rrd"
        result.recording = write_recording(index, out, {"instance": instance},
                                           runs=[result.runs[RECORDED]], run_sequences=True)
        log(f"rerun recording of {instance}: {result.recording}\n"
            f"  open it with: rerun {result.recording}   (pip install rerun-sdk brings the viewer)")
    result.seconds = time.perf_counter() - t0
    log(f"\ndemo done in {result.seconds:.0f} s; everything is under {base}")
    return result


def _recorded_instance(run_dir: Path) -> str:
    """The first taught instance of an hri run (sorted), for the recording."""
    from ivos_bench.errors import IvosError
    from ivos_bench.run_folder import RUN_JSON, read_run_json

    run = read_run_json(run_dir)
    instances = sorted(u["instance"] for u in run.get("units", []) if u.get("instance"))
    if not instances:
        raise IvosError("the run taught no instance", file=run_dir / RUN_JSON)
    return instances[0]
