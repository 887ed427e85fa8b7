"""``process_map``: workers run with the caller's environment as it is when the pool
starts, even from a forkserver started earlier with another."""

from __future__ import annotations

import os

import pytest

from ivos_bench.parallel import process_map, start_forkserver

VAR = "IVOS_TEST_PARALLEL_ENVIRONMENT"


def test_workers_take_the_environment_of_the_call(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(VAR, raising=False)
    start_forkserver()  # running now, without the variable
    monkeypatch.setenv(VAR, "set after the forkserver started")
    with process_map(os.getenv, [VAR] * 4, workers=2) as got:
        assert list(got) == ["set after the forkserver started"] * 4
    monkeypatch.delenv(VAR)
    with process_map(os.getenv, [VAR] * 4, workers=2) as got:
        assert list(got) == [None] * 4


def test_results_keep_the_order_of_the_jobs() -> None:
    jobs = [f"IVOS_TEST_UNSET_{i}" for i in range(9)] + ["PATH"]
    with process_map(os.getenv, jobs, workers=3) as got:
        assert list(got) == [None] * 9 + [os.environ["PATH"]]
