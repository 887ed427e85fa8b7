"""``ivos-bench demo``: generate the ``small`` synthetic world into the cache and say what
it made (the end-to-end run on top of it grows here)."""

from __future__ import annotations

import os
from pathlib import Path

import click


def demo_cache() -> Path:
    """``$IVOS_BENCH_CACHE`` or ``~/.cache/ivos-bench/demo``."""
    env = os.environ.get("IVOS_BENCH_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "ivos-bench" / "demo"


@click.command("demo")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the world.")
@click.option("--force", is_flag=True, help="Regenerate the world even if it is cached.")
def demo(seed: int, force: bool) -> None:
    """Generate the small synthetic world (raw IVOS layout + DAVIS training videos) into
    $IVOS_BENCH_CACHE or ~/.cache/ivos-bench/demo, reusing it when already there."""
    from ivos_bench.synth import generate

    base = demo_cache() / f"small-seed{seed}"
    for layout in ("raw", "davis"):
        out = base / layout
        if out.is_dir() and any(out.iterdir()) and not force:
            click.echo(f"{layout}: {out} (cached)")
            continue
        r = generate(out, "small", seed, layout, force=force)
        click.echo(f"{layout}: {out}: {r.sequences} sequences, {r.frames} frames, "
                   f"{r.annotated_frames} annotated, {r.regions} regions in {r.seconds:.1f} s")
