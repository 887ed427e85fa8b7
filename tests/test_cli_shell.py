"""The CLI's shell: verb listing, version, error reporting and start-up cost."""

from __future__ import annotations

import subprocess
import sys
import types

import click
import pytest
from cli_main import run_main

import ivos_bench
from ivos_bench import cli
from ivos_bench.errors import InputUnreadable, IvosError


@pytest.fixture()
def fake_verbs(monkeypatch: pytest.MonkeyPatch) -> None:
    """Register throwaway verbs that fail in the ways real verbs can."""
    module = types.ModuleType("ivos_bench_fake_verbs")

    @click.command()
    def located() -> None:
        """Fail with a located IvosError."""
        raise IvosError("polygon has 2 distinct vertices", file="a.json", frame=3, region=1)

    @click.command()
    def unreadable() -> None:
        """Fail with an unreadable input."""
        raise InputUnreadable("not a VIA file", file="b.csv")

    @click.command()
    def crash() -> None:
        """Fail with an unexpected bug."""
        raise ZeroDivisionError("boom")

    module.located = located  # type: ignore[attr-defined]
    module.unreadable = unreadable  # type: ignore[attr-defined]
    module.crash = crash  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "ivos_bench_fake_verbs", module)
    for name in ("located", "unreadable", "crash"):
        monkeypatch.setitem(cli.VERBS, name, (f"ivos_bench_fake_verbs:{name}", f"fake {name}"))


def test_help_lists_every_verb_with_its_summary(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_main(["--help"], capsys)
    assert code == 0
    commands = out.split("Commands:", 1)[1].splitlines()
    for verb, (_, summary) in cli.VERBS.items():
        line = next(ln for ln in commands if ln.strip().startswith(verb + " "))
        assert summary.split()[0] in line


def test_every_registered_verb_imports_and_has_help(capsys: pytest.CaptureFixture[str]) -> None:
    for verb in cli.VERBS:
        code, out, _ = run_main([verb, "--help"], capsys)
        assert code == 0, verb
        assert "Usage:" in out


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_main(["--version"], capsys)
    assert code == 0
    assert ivos_bench.__version__ in out


def test_located_error_is_one_line_without_traceback(fake_verbs: None,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run_main(["located"], capsys)
    assert code == 1
    assert err.strip() == "error: a.json, frame 3, region 1: polygon has 2 distinct vertices"
    assert "Traceback" not in err


def test_unreadable_input_exits_2(fake_verbs: None, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run_main(["unreadable"], capsys)
    assert code == 2
    assert "b.csv: not a VIA file" in err


def test_unexpected_exception_is_one_line_and_debug_shows_traceback(
        fake_verbs: None, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run_main(["crash"], capsys)
    assert code == 1
    assert "ZeroDivisionError: boom" in err and "--debug" in err
    assert "Traceback" not in err
    with pytest.raises(ZeroDivisionError):
        cli.main(["--debug", "crash"])


def test_unknown_verb_is_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run_main(["no-such-verb"], capsys)
    assert code == 2
    assert "No such command" in err


def test_help_imports_no_heavy_module() -> None:
    probe = (
        "import sys\n"
        "from ivos_bench.cli import main\n"
        "try:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
        "heavy = [m for m in ('torch', 'rerun', 'numpy', 'pandas', 'cv2', 'skimage')\n"
        "         if m in sys.modules]\n"
        "print('HEAVY=' + ','.join(heavy))\n"
    )
    result = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                            check=True)
    assert result.stdout.strip().splitlines()[-1] == "HEAVY="


def test_each_verb_summary_fits_one_line_of_an_80_column_terminal() -> None:
    width = max(len(v) for v in cli.VERBS) + 4
    assert all(width + len(summary) <= 78 for _, summary in cli.VERBS.values())
