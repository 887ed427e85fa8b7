"""Fixtures of the object-storage tests: ``s3`` (a moto S3 server for the session, its
environment set while the session runs), ``s3_bucket`` (a fresh bucket per test),
``tiny_world`` (the tiny synthetic world and its index on the local disk) and
``storage_settings`` (restores the storage options a test configures)."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import pytest
from s3_server import S3Server


@pytest.fixture(scope="session")
def s3() -> Iterator[S3Server]:
    pytest.importorskip("moto.server", reason="moto[server] is not installed (the dev extra)")
    pytest.importorskip("s3fs", reason="s3fs is not installed (the s3 extra)")
    server = S3Server.start()
    saved = {k: os.environ.get(k) for k in server.env}
    os.environ.update(server.env)
    try:
        yield server
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
        server.stop()


@pytest.fixture
def s3_bucket(s3: S3Server) -> str:
    """``s3://<a new bucket>``."""
    return f"s3://{s3.bucket()}"


@pytest.fixture(scope="session")
def tiny_world(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """The tiny synthetic world (seed 0) and its index, on the local disk."""
    from ivos_bench.index.build import build_index
    from ivos_bench.synth import generate

    base = tmp_path_factory.mktemp("tiny")
    generate(base / "world", "tiny", 0, progress=False)
    build_index(base / "world", base / "world.index", progress=False)
    return base / "world", base / "world.index"


@pytest.fixture(scope="session")
def local_run(tiny_world: tuple[Path, Path], tmp_path_factory: pytest.TempPathFactory
              ) -> Path:
    """The reference RUN_DIR: the ``motion`` segmenter (its predictions depend on the
    frames' pixels) under hri on the tiny world, probabilities saved, index and dataset
    on the local disk."""
    from ivos_bench.harness import run_segmenter

    out = tmp_path_factory.mktemp("local") / "run"
    assert run_segmenter(tiny_world[1], "motion", "hri", out, progress=False,
                         save_probabilities=True).ok
    return out
