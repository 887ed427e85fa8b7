"""--storage-option on the reading verbs (info, validate) over a real S3 API (moto's
server), with the endpoint given only on the command line; path-or-URI arguments."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from cli_main import run_main
from s3_server import S3Server

from ivos_bench.index.build import build_index
from ivos_bench.synth import generate


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> Path:
    base = tmp_path_factory.mktemp("cli-tiny")
    generate(base / "world", preset="tiny", seed=0, progress=False)
    build_index(base / "world", base / "world.index", progress=False)
    return base


def test_info_and_validate_read_s3_with_the_endpoint_option_only(
        tiny: Path, s3: S3Server, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    bucket = f"s3://{s3.bucket('cli')}"
    s3.upload(tiny / "world", f"{bucket}/world")
    s3.upload(tiny / "world.index", f"{bucket}/world.index")
    monkeypatch.delenv("AWS_ENDPOINT_URL")
    option = ["--storage-option", f"endpoint_url={s3.endpoint}"]
    code, local, _ = run_main(["info", str(tiny / "world.index"), "--json"], capsys)
    assert code == 0
    code, remote, err = run_main(["info", f"{bucket}/world.index", "--json", *option], capsys)
    assert code == 0, err
    ours, theirs = json.loads(remote), json.loads(local)
    assert ours.pop("index") == f"{bucket}/world.index"
    theirs.pop("index")
    assert ours == theirs and ours["totals"]
    code, local, _ = run_main(["validate", str(tiny / "world"), "--json"], capsys)
    code_s3, remote, err = run_main(["validate", f"{bucket}/world", "--json", *option], capsys)
    assert code_s3 == code, err
    assert json.loads(remote)["summary"] == json.loads(local)["summary"]


@pytest.mark.parametrize("verb", [["evaluate", "--protocol", "hri", "--results", "."],
                                  ["view", "--save", "x.rrd"], ["export", "--to", "coco",
                                                                 "-o", "out"]])
def test_a_missing_local_index_is_a_usage_error_naming_it(
        verb: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    missing = tmp_path / "nothing"
    code, _, err = run_main([verb[0], str(missing), *verb[1:]], capsys)
    assert code != 0 and "Traceback" not in err
    assert str(missing) in err


def test_a_file_uri_is_a_local_path(tiny: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run_main(["info", f"file://{tiny / 'world.index'}", "--json"], capsys)
    assert code == 0, err
    code, out2, _ = run_main(["info", str(tiny / "world.index"), "--json"], capsys)
    assert out == out2
