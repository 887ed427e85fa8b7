"""Fixtures of the object-storage tests: ``s3`` (a moto S3 server for the session, its
environment set while the session runs) and ``s3_bucket`` (a fresh bucket per test)."""

from __future__ import annotations

import os
from collections.abc import Iterator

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
