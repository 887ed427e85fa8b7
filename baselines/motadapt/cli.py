"""``ivos-bench train``: train the MotAdapt teacher or student on an index (docs/motadapt.md).

A plugin verb, registered in the ``ivos_bench.commands`` entry-point group
(docs/plugins.md); torch is imported only when it runs, not for ``--help``.
"""

from __future__ import annotations

import click


@click.command("train")
@click.argument("network", type=click.Choice(["teacher", "student"]))
@click.option("--data", "data", required=True, type=click.Path(exists=True, file_okay=False),
              help="Index to train on (DAVIS layout or any index with annotated frames; "
                   "its 'train' split when it has one).")
@click.option("-o", "--out", "out", required=True, type=click.Path(dir_okay=False),
              help="Weights file to write (.pt); the checkpoint goes to OUT.ckpt.")
@click.option("--config", "config", type=click.Choice(["lite", "paper"]), default="lite",
              show_default=True, help="Network preset.")
@click.option("--steps", type=click.IntRange(min=1), default=2000, show_default=True,
              help="Optimisation steps in total (with --resume: up to this many).")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed (init and batches).")
@click.option("--batch", type=click.IntRange(min=1), default=4, show_default=True)
@click.option("--lr", type=click.FloatRange(min=0, min_open=True), default=1e-3,
              show_default=True, help="Adam learning rate.")
@click.option("--max-side", type=click.IntRange(min=16), default=320, show_default=True,
              help="Frames are resized to at most this long side (px) for training.")
@click.option("--crop", type=click.IntRange(min=16), default=160, show_default=True,
              help="Random crops of at most this many px a side.")
@click.option("--threads", type=click.IntRange(min=1), default=1, show_default=True,
              help="CPU threads (results are reproducible for the same thread count; "
                   "1 is fastest on a shared machine).")
@click.option("--checkpoint-every", type=click.IntRange(min=1), default=100,
              show_default=True, help="Steps between checkpoints.")
@click.option("--augment", type=click.Choice(["basic", "variety"]), default="basic",
              show_default=True,
              help="basic: random crops, mirroring and brightness (the bundled weights); "
                   "variety: those, then white balance, exposure, gamma, blur, sensor noise, "
                   "JPEG compression and (students) natural-texture backgrounds "
                   "(docs/motadapt.md).")
@click.option("--device", default="auto", show_default=True,
              help="auto (CUDA when present, else the CPU), cpu, cuda, cuda:1, ...")
@click.option("--resume", is_flag=True, help="Continue from OUT.ckpt.")
def train(network: str, data: str, out: str, config: str, steps: int, seed: int, batch: int,
          lr: float, max_side: int, crop: int, threads: int, checkpoint_every: int,
          augment: str, device: str, resume: bool) -> None:
    """Train a fresh NETWORK (teacher or student) of --config on the index --data: every
    annotated frame is a sample (foreground = any object, void ignored)."""
    from baselines.motadapt.train import TrainSettings
    from baselines.motadapt.train import train as run_training
    from ivos_bench import open_index

    idx = open_index(data)
    settings = TrainSettings(steps=steps, seed=seed, batch=batch, lr=lr, max_side=max_side,
                             crop=crop, checkpoint_every=checkpoint_every, threads=threads,
                             augment=augment, device=device)
    fingerprint = getattr(getattr(idx, "info", None), "fingerprint", None)
    losses = run_training(network, idx, out, config=config, settings=settings, resume=resume,
                          fingerprint=fingerprint)
    tail = losses[-20:]
    if tail:
        click.echo(f"final loss (mean of last {len(tail)} steps): {sum(tail) / len(tail):.4f}")
    click.echo(f"wrote {out}")
