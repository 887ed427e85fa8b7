"""What the harness adds to ivos_bench.storage: the settings a worker takes, and the
batch writer of a folder in a store."""

from __future__ import annotations

import pickle
import uuid
from pathlib import Path

import pytest

from ivos_bench import storage
from ivos_bench.atomic import AtomicWriter
from ivos_bench.storage import StoreWriter, apply_settings, as_path, batch_writer, settings

pytest.importorskip("fsspec")


def test_settings_carry_the_options_to_a_worker_and_hide_their_values(
        storage_settings: None) -> None:
    storage.configure({})
    assert settings() is None  # nothing set: a worker keeps its own
    storage.configure({"key": "AKIDEXAMPLE", "secret": "hunter2-secret",
                       "client_kwargs": {"region_name": "eu-west-1"}})
    given = settings()
    assert given is not None
    assert "hunter2" not in repr(given) and "AKID" not in repr(given)
    assert "secret" in repr(given)
    shipped = pickle.loads(pickle.dumps(given))  # what an executor sends
    token = storage.settings_token()
    storage.configure({})
    assert storage.settings_token() != token
    apply_settings(None)  # no settings: nothing changes
    assert settings() is None
    apply_settings(shipped)
    assert settings() == given and storage.settings_token() == token


def test_store_writer_publishes_a_batch_on_sync_only() -> None:
    root = as_path(f"memory://writer-{uuid.uuid4().hex}/run")
    writer = batch_writer(root)
    assert isinstance(writer, StoreWriter)
    writer.write("predictions/a/000.png", b"one")
    writer.write("predictions/a/001.png", b"two")
    writer.write("predictions/a/000.png", b"again")  # staged again: replaced
    assert not (root / "predictions/a/000.png").exists()
    writer.sync()
    assert (root / "predictions/a/000.png").read_bytes() == b"again"
    assert (root / "predictions/a/001.png").read_bytes() == b"two"
    writer.write("run.json", b"{}")
    writer.sync()
    assert (root / "run.json").read_bytes() == b"{}"
    writer.sync()  # nothing staged: nothing happens
    root.remove_tree()


def test_batch_writer_of_a_local_folder_is_the_atomic_writer(tmp_path: Path) -> None:
    writer = batch_writer(tmp_path)
    assert isinstance(writer, AtomicWriter)
    writer.write("x/y.bin", b"z")
    writer.sync()
    assert (tmp_path / "x" / "y.bin").read_bytes() == b"z"
    storage.remove_tree(tmp_path / "x")
    assert not (tmp_path / "x").exists()
    storage.remove_tree(tmp_path / "x")  # missing: nothing
