"""``ivos-bench demo``: the end-to-end path on the bundled synthetic world."""

from __future__ import annotations

from pathlib import Path

import click

from ivos_bench.demo import DEMO_SEGMENTERS
from ivos_bench.vocab import DEMO_PRESETS


@click.command("demo")
@click.option("-o", "--out", "out", type=click.Path(file_okay=False, path_type=Path),
              default=None, help="Demo folder [default: $IVOS_BENCH_CACHE or "
              "~/.cache/ivos-bench/demo, then <PRESET>-seed<SEED>].")
@click.option("--preset", type=click.Choice(DEMO_PRESETS), default="small",
              show_default=True, help="World size: tiny (under a minute), small (a few minutes), "
              "medium (twice small's taught instances, about twice the time).")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the world and runs.")
@click.option("--regenerate", "--force", "regenerate", is_flag=True,
              help="Regenerate the synthetic world even if it is cached.")
@click.option("--workers", type=click.IntRange(min=1), default=1, show_default=True,
              help="Worker processes per run.")
@click.option("--segmenter", "segmenters", multiple=True,
              type=click.Choice([spec for spec, _ in DEMO_SEGMENTERS]),
              help="Run only these segmenters (repeatable) [default: all].")
def demo(out: Path | None, preset: str, seed: int, regenerate: bool, workers: int,
         segmenters: tuple[str, ...]) -> None:
    """Run the whole path on the small (or --preset) synthetic world: generate it (once,
    cached), index it and print its summary, run the simple baselines and MotAdapt under
    the hri protocol and print their mIoU beside the paper's, add the runs to a
    leaderboard in the demo folder and render it, and write a rerun recording of one
    taught instance."""
    from ivos_bench.demo import run_demo

    run_demo(out, preset=preset, seed=seed, regenerate=regenerate, workers=workers,
             segmenters=segmenters or None, log=click.echo)
