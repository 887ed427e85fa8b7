"""`ivos-bench synth` and `ivos-bench demo` on the command line."""

from __future__ import annotations

from pathlib import Path

import pytest

from ivos_bench.cli import main


def _run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as exc:
        main(args)
    out = capsys.readouterr()
    return int(exc.value.code or 0), out.out, out.err


def test_synth_writes_and_refuses_to_overwrite(tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "d"
    code, stdout, _ = _run(["synth", str(out), "--preset", "tiny", "--layout", "davis",
                            "--seed", "2"], capsys)
    assert code == 0 and "3 sequences" in stdout
    assert (out / "ImageSets" / "2017" / "train.txt").exists()
    code, _, err = _run(["synth", str(out), "--preset", "tiny", "--layout", "davis"], capsys)
    assert code != 0 and "not empty" in err and "Traceback" not in err
    code, _, _ = _run(["synth", str(out), "--preset", "tiny", "--layout", "davis", "--force"],
                      capsys)
    assert code == 0
    code, _, err = _run(["synth", str(tmp_path / "x"), "--preset", "nope"], capsys)
    assert code != 0 and "nope" in err


def test_synth_passes_the_via_options_through(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    from ivos_bench.annotations import read_via

    out = tmp_path / "raw"
    code, stdout, _ = _run(["synth", str(out), "--preset", "tiny", "--via-version", "3",
                            "--via-format", "csv"], capsys)
    assert code == 0 and "raw layout" in stdout
    files = sorted(out.rglob("annotations.*"))
    assert files and all(f.name == "annotations.csv" for f in files)
    assert read_via(files[0]).version == 3
