"""Resume by sequence: an interrupted unit keeps the evaluated sequences it finished, and
``--resume`` re-teaches it and segments only the rest; the outputs are the bytes of an
uninterrupted run."""

from __future__ import annotations

import concurrent.futures
import json
from collections import Counter
from pathlib import Path

import pytest
from digests import run_digest
from harness_data import plugin

from ivos_bench import run_folder as rf
from ivos_bench.harness import run_segmenter

SPEC = plugin("StopsInSecondSequence")


def _segmented(log: Path) -> Counter[str]:
    lines = log.read_text().splitlines() if log.is_file() else []
    log.unlink(missing_ok=True)
    return Counter(lines)


@pytest.fixture()
def env(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> dict[str, Path]:
    paths = {"log": tmp_path / "segmented.log", "flag": tmp_path / "stop.flag"}
    monkeypatch.setenv("IVOS_TEST_SEGMENT_LOG", str(paths["log"]))
    monkeypatch.setenv("IVOS_TEST_STOP_FLAG", str(paths["flag"]))
    return paths


def test_an_interrupted_unit_resumes_at_the_sequence_in_flight(
        release_index: Path, tmp_path: Path, env: dict[str, Path]) -> None:
    whole = tmp_path / "whole"
    assert run_segmenter(release_index, SPEC, "hri", whole, progress=False,
                         save_probabilities=True).ok
    uninterrupted = _segmented(env["log"])

    out = tmp_path / "run"
    env["flag"].touch()
    with pytest.raises(KeyboardInterrupt):
        run_segmenter(release_index, SPEC, "hri", out, progress=False,
                      save_probabilities=True)
    before = _segmented(env["log"])
    run = json.loads((out / rf.RUN_JSON).read_text())
    assert run["status"] == "interrupted"
    first_unit = run["units"][0]
    assert first_unit["status"] == "pending"
    finished = [d["sequence_id"] for d in first_unit["sequences_done"]]
    assert len(finished) == 1  # the first evaluated sequence, kept
    assert (out / rf.unit_part_file(0, 0)).is_file()

    result = run_segmenter(release_index, SPEC, "hri", out, resume=True, progress=False,
                           save_probabilities=True)
    assert result.ok
    after = _segmented(env["log"])
    assert after[finished[0]] == uninterrupted[finished[0]] - before[finished[0]]
    # frames segmented twice: only the one frame in flight when the run stopped
    assert sum((before + after).values()) == sum(uninterrupted.values()) + 1
    assert run_digest(out) == run_digest(whole)
    assert result.run["summary"]["frames_scored"] == len(result.scores)


def test_a_killed_worker_process_loses_only_its_sequence_in_flight(
        release_index: Path, tmp_path: Path, env: dict[str, Path],
        monkeypatch: pytest.MonkeyPatch) -> None:
    whole = tmp_path / "whole"
    assert run_segmenter(release_index, SPEC, "hri", whole, progress=False).ok
    uninterrupted = _segmented(env["log"])

    out = tmp_path / "run"
    env["flag"].touch()
    monkeypatch.setenv("IVOS_TEST_STOP_HOW", "exit")
    with pytest.raises(concurrent.futures.process.BrokenProcessPool):
        run_segmenter(release_index, SPEC, "hri", out, workers=2, progress=False)
    before = _segmented(env["log"])
    run = json.loads((out / rf.RUN_JSON).read_text())
    kept = {(u["ordinal"], d["sequence_id"]) for u in run["units"]
            for d in u["sequences_done"] if u["status"] != "done"}
    assert kept  # the killed unit's first sequence survived its worker

    assert run_segmenter(release_index, SPEC, "hri", out, resume=True, progress=False).ok
    after = _segmented(env["log"])
    redone = sum((before + after).values()) - sum(uninterrupted.values())
    # per worker at most the sequence in flight is segmented again (here: 2 workers,
    # 2 units, the other unit cut short by the broken pool)
    longest = max(uninterrupted.values())
    assert 1 <= redone <= 2 * longest
    assert run_digest(out) == run_digest(whole)


def test_worker_processes_see_the_environment_of_the_run(
        release_index: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A forkserver already running (here started first, as ``index`` starts one) was
    started with another environment: the run's workers still get the caller's."""
    from ivos_bench.parallel import start_forkserver

    monkeypatch.delenv("IVOS_TEST_SEGMENT_LOG", raising=False)
    start_forkserver()
    log = tmp_path / "segmented.log"
    monkeypatch.setenv("IVOS_TEST_SEGMENT_LOG", str(log))
    assert run_segmenter(release_index, SPEC, "hri", tmp_path / "run", workers=2,
                         progress=False).ok
    assert sum(_segmented(log).values()) > 0  # the workers wrote where the variable says
