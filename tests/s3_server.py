"""A real S3 API for the tests: moto's server in its own process on a free local port.

``S3Server.start()`` launches ``python -m moto.server``, waits until it answers and gives
the environment a client or a worker process needs (``AWS_ENDPOINT_URL`` and dummy
credentials: s3fs/botocore read them as they would on a real cluster). ``bucket()``
makes a fresh bucket; ``stop()`` ends the server (its data lived in its memory only).
Tests use it through the ``s3`` fixture of ``tests/storage/conftest.py``; they are
skipped with the reason when moto or s3fs is not installed.
"""

from __future__ import annotations

import itertools
import os
import socket
import subprocess
import sys
import time
import urllib.request
from dataclasses import dataclass, field
from pathlib import Path

_COUNTER = itertools.count()


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@dataclass
class S3Server:
    """A running moto server: ``endpoint`` its URL, ``env`` the variables that point
    boto/s3fs at it."""

    process: subprocess.Popen[bytes]
    endpoint: str
    env: dict[str, str] = field(default_factory=dict)

    @classmethod
    def start(cls, timeout_s: float = 30.0) -> S3Server:
        port = free_port()
        proc = subprocess.Popen([sys.executable, "-m", "moto.server", "-H", "127.0.0.1",
                                 "-p", str(port)],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        endpoint = f"http://127.0.0.1:{port}"
        deadline = time.monotonic() + timeout_s
        while True:
            try:
                urllib.request.urlopen(f"{endpoint}/moto-api/", timeout=1).close()
                break
            except OSError:
                if proc.poll() is not None or time.monotonic() > deadline:
                    proc.kill()
                    raise RuntimeError("the moto S3 server did not start") from None
                time.sleep(0.1)
        env = {"AWS_ENDPOINT_URL": endpoint, "AWS_ACCESS_KEY_ID": "testing",
               "AWS_SECRET_ACCESS_KEY": "testing-secret", "AWS_DEFAULT_REGION": "us-east-1"}
        return cls(proc, endpoint, env)

    def stop(self) -> None:
        self.process.terminate()
        try:
            self.process.wait(10)
        except subprocess.TimeoutExpired:
            self.process.kill()

    def filesystem(self):
        import s3fs

        return s3fs.S3FileSystem(endpoint_url=self.endpoint, key=self.env["AWS_ACCESS_KEY_ID"],
                                 secret=self.env["AWS_SECRET_ACCESS_KEY"],
                                 skip_instance_cache=True)

    def bucket(self, stem: str = "ivos") -> str:
        """A new empty bucket; its name (unique within the session)."""
        name = f"{stem}-{os.getpid()}-{next(_COUNTER)}"
        self.filesystem().mkdir(name)
        return name

    def upload(self, folder: Path, uri: str) -> int:
        """Copy every file below ``folder`` to ``uri`` (``s3://bucket/prefix``), keys
        relative to ``folder``; the number of files."""
        fs = self.filesystem()
        base = uri.removeprefix("s3://").rstrip("/")
        n = 0
        for p in sorted(folder.rglob("*")):
            if p.is_file():
                fs.pipe_file(f"{base}/{p.relative_to(folder).as_posix()}", p.read_bytes())
                n += 1
        return n
