"""The Dask executor gives the local executor's results, on an existing cluster."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest
from harness_data import plugin

from ivos_bench.errors import IvosError
from ivos_bench.harness import run_segmenter

distributed = pytest.importorskip("distributed")


def _cluster(n_workers: int) -> distributed.LocalCluster:
    """A loopback TCP cluster of in-process workers with one thread each."""
    return distributed.LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=False,
                                    protocol="tcp", host="127.0.0.1", dashboard_address=None)


def _files(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*.png"))}


def test_dask_cluster_matches_local(release_index: Path, tmp_path: Path) -> None:
    local = run_segmenter(release_index, plugin("SeededNoise"), "hri", tmp_path / "local",
                          progress=False, seed=5, save_probabilities=True)
    with _cluster(2) as cluster:
        remote = run_segmenter(release_index, plugin("SeededNoise"), "hri", tmp_path / "dask",
                               progress=False, seed=5, save_probabilities=True,
                               executor="dask", address=cluster.scheduler_address)
    assert remote.ok and remote.run["options"]["executor"] == "dask"
    assert _files(tmp_path / "local") == _files(tmp_path / "dask")
    pd.testing.assert_frame_equal(local.scores, remote.scores)


def test_dask_failures_are_recorded_like_local(release_index: Path, tmp_path: Path) -> None:
    with _cluster(1) as cluster:
        result = run_segmenter(release_index, plugin("FailOnMug"), "hri", tmp_path / "run",
                               progress=False, executor="dask",
                               address=cluster.scheduler_address)
    assert [f["unit"] for f in result.failures] == ["mug1"]
    assert result.run["units"][0]["status"] == "done"


def test_unreachable_scheduler_is_a_clear_error(release_index: Path, tmp_path: Path,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("ivos_bench.harness.executors.CONNECT_TIMEOUT_S", 1.0)
    with pytest.raises(IvosError, match=r"cannot connect to the Dask scheduler at tcp://127\.0"):
        run_segmenter(release_index, "oracle", "hri", tmp_path / "run", progress=False,
                      executor="dask", address="tcp://127.0.0.1:9")
    with pytest.raises(IvosError, match=r"--address is for --executor dask"):
        run_segmenter(release_index, "oracle", "hri", tmp_path / "run", progress=False,
                      address="tcp://127.0.0.1:9")
