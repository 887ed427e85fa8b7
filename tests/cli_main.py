"""Calling the ``ivos-bench`` console entry point in-process, as a shell would."""

from __future__ import annotations

import pytest

from ivos_bench import cli


def run_main(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    """``ivos-bench ARGV``: its exit status, stdout and stderr."""
    with pytest.raises(SystemExit) as exc:
        cli.main(argv)
    out, err = capsys.readouterr()
    code = exc.value.code
    return (code if isinstance(code, int) else 1), out, err
