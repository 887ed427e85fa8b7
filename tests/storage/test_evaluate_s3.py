"""``evaluate`` with the index, the results folder and the outputs in object storage (a
real S3 API: moto's server) or in ``memory://``: the same numbers and the same output
bytes as on local disk, and one-line errors naming the URI."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest
from cli_main import run_main
from s3_server import S3Server
from storage_worlds import World, copy_to_memory, make_world, store_tree, tree, upload_world

from ivos_bench import storage
from ivos_bench.evaluate import evaluate_results
from ivos_bench.index.build import build_index

PROTOCOL = "hri"


@pytest.fixture(scope="module")
def world(tmp_path_factory: pytest.TempPathFactory) -> World:
    return make_world(tmp_path_factory.mktemp("eval-world"))


@pytest.fixture(scope="module")
def s3_world(s3: S3Server, world: World) -> str:
    """``s3://bucket`` holding ``world/`` (the dataset), ``results/`` and
    ``world.index`` built from the bucket by ``ivos-bench index``."""
    return upload_world(s3, world, "eval", results=world.results)


def _summary(path_json: dict[str, object]) -> dict[str, object]:
    return {k: v for k, v in path_json.items() if k not in ("results", "index")}


def test_s3_index_results_and_output_match_local_disk(
        world: World, s3_world: str, s3: S3Server, tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    local_out = tmp_path / "eval"
    code, local_table, _ = run_main(["evaluate", str(world.index), "--results",
                                     str(world.results), "--protocol", PROTOCOL, "-o",
                                     str(local_out)], capsys)
    assert code == 0
    code, s3_table, err = run_main(["evaluate", f"{s3_world}/world.index", "--results",
                                    f"{s3_world}/results", "--protocol", PROTOCOL, "-o",
                                    f"{s3_world}/eval"], capsys)
    assert code == 0, err
    assert s3_table == local_table  # the printed score table
    assert f"wrote {s3_world}/eval" in err
    local = tree(local_out)
    remote = store_tree(s3.filesystem(), f"{s3_world.removeprefix('s3://')}/eval")
    assert sorted(remote) == sorted(local)
    for name in local:  # every CSV and the Parquet byte for byte; the JSON names the inputs
        if name != "evaluation.json":
            assert remote[name] == local[name], name
    ours, theirs = json.loads(remote["evaluation.json"]), json.loads(local["evaluation.json"])
    assert _summary(ours) == _summary(theirs)
    assert ours["results"] == f"{s3_world}/results"
    assert ours["index"] == f"{s3_world}/world.index"


def test_worker_processes_open_the_store_with_the_storage_options(
        world: World, s3_world: str, s3: S3Server, monkeypatch: pytest.MonkeyPatch,
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--workers 2: each worker gets the index and the results folder pickled with their
    filesystem, --storage-option endpoint_url included (not in the environment here)."""
    monkeypatch.delenv("AWS_ENDPOINT_URL")
    code, _, _ = run_main(["evaluate", str(world.index), "--results", str(world.results),
                           "--protocol", PROTOCOL, "-o", str(tmp_path / "local")], capsys)
    assert code == 0
    code, _, err = run_main(["evaluate", f"{s3_world}/world.index", "--results",
                             f"{s3_world}/results", "--protocol", PROTOCOL, "--workers", "2",
                             "--storage-option", f"endpoint_url={s3.endpoint}",
                             "-o", str(tmp_path / "s3")], capsys)
    assert code == 0, err
    for name in ("scores.parquet", "global_results.csv", "per-sequence_results-val.csv"):
        assert (tmp_path / "s3" / name).read_bytes() == (tmp_path / "local" / name).read_bytes()


def test_results_on_s3_against_a_local_index(world: World, s3_world: str) -> None:
    local = evaluate_results(world.index, world.results, PROTOCOL, progress=False)
    mixed = evaluate_results(world.index, f"{s3_world}/results", PROTOCOL, workers=2,
                             progress=False)
    pd.testing.assert_frame_equal(mixed.scores, local.scores)
    pd.testing.assert_frame_equal(mixed.global_table(), local.global_table())
    assert mixed.results_dir == f"{s3_world}/results"


def test_a_missing_prediction_object_is_one_line_naming_the_uri(
        world: World, s3: S3Server, capsys: pytest.CaptureFixture[str]) -> None:
    bucket = f"s3://{s3.bucket('eval-missing')}"
    s3.upload(world.index, f"{bucket}/world.index")
    n = s3.upload(world.results, f"{bucket}/results")
    fs = s3.filesystem()
    victim = sorted(fs.find(f"{bucket.removeprefix('s3://')}/results"))[n // 2]
    fs.rm_file(victim)
    code, out, err = run_main(["evaluate", f"{bucket}/world.index", "--results",
                               f"{bucket}/results", "--protocol", "unsupervised"], capsys)
    assert code != 0 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    assert lines[0].startswith(f"error: {bucket}/results: 1 prediction(s) missing: ")
    assert victim.rsplit("/", 1)[-1] in lines[0]
    code, _, err = run_main(["evaluate", f"{bucket}/world.index", "--results",
                             f"{bucket}/no-such-folder", "--protocol", PROTOCOL], capsys)
    assert code != 0
    assert err.strip() == f"error: {bucket}/no-such-folder: results folder not found"


def test_a_missing_local_index_is_still_click_s_usage_error(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run_main(["evaluate", str(tmp_path / "nothing"), "--results",
                             str(tmp_path), "--protocol", PROTOCOL], capsys)
    assert code == 2
    assert "Invalid value for 'INDEX'" in err and "does not exist" in err


def test_memory_store_scores_in_one_process(world: World, tmp_path: Path) -> None:
    """memory:// lives in this process only: --workers is ignored there, and the
    numbers and output bytes are those of the local files."""
    copy_to_memory(world.root, "memory://eval/world")
    copy_to_memory(world.results, "memory://eval/results")
    build_index("memory://eval/world", "memory://eval/world.index", progress=False)
    local = evaluate_results(world.index, world.results, PROTOCOL, progress=False)
    mem = evaluate_results("memory://eval/world.index", "memory://eval/results", PROTOCOL,
                           workers=2, progress=False)
    pd.testing.assert_frame_equal(mem.scores, local.scores)
    mem.write("memory://eval/out")
    local.write(tmp_path / "out")
    written = storage.as_path("memory://eval/out")
    assert isinstance(written, storage.StorePath)
    for name, data in tree(tmp_path / "out").items():
        if name != "evaluation.json":
            assert (written / name).read_bytes() == data, name
