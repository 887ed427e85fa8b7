"""ivos_bench.progress: a bar on stderr only on a terminal or when asked, items passed through."""

from __future__ import annotations

import subprocess
import sys

import pytest

from ivos_bench.progress import progress_bar, show_progress


class _Stderr:
    def __init__(self, tty: bool) -> None:
        self.tty = tty
        self.text = ""

    def isatty(self) -> bool:
        return self.tty

    def write(self, s: str) -> int:
        self.text += s
        return len(s)

    def flush(self) -> None:
        pass


@pytest.mark.parametrize("tty", [False, True])
def test_shown_on_a_terminal_unless_told(tty: bool, monkeypatch: pytest.MonkeyPatch) -> None:
    err = _Stderr(tty)
    monkeypatch.setattr(sys, "stderr", err)
    assert show_progress() is tty
    assert show_progress(True) is True and show_progress(False) is False
    assert list(progress_bar(["a", "b", "c"], desc="files", unit="file")) == ["a", "b", "c"]
    assert ("files" in err.text and "3/3" in err.text and "file" in err.text) is tty
    err.text = ""
    assert list(progress_bar(range(2), show=False)) == [0, 1]
    assert err.text == ""


def test_counting_bar_and_forced_bar(monkeypatch: pytest.MonkeyPatch) -> None:
    err = _Stderr(False)
    monkeypatch.setattr(sys, "stderr", err)
    with progress_bar(total=5, desc="evaluate", unit="chunk", show=True, initial=1) as bar:
        bar.update(4)
    assert "evaluate" in err.text and "5/5" in err.text and "chunk" in err.text
    err.text = ""
    with progress_bar(total=5, desc="hidden") as bar:  # not a terminal: nothing written
        bar.update(5)
    assert err.text == ""


def test_tqdm_is_imported_only_for_a_bar() -> None:
    code = ("import sys, ivos_bench.progress as p; assert 'tqdm' not in sys.modules; "
            "list(p.progress_bar([1], show=False)); assert 'tqdm' in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)
