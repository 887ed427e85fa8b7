"""The plugin guide's example is real: it loads from its file and runs under the harness."""

from __future__ import annotations

import re
from pathlib import Path

from ivos_bench.harness import run_segmenter

DOC = Path(__file__).resolve().parents[2] / "docs" / "plugins.md"


def test_plugins_md_example_runs(release_index: Path, tmp_path: Path) -> None:
    code = re.search(r"```python\n(.*?)```", DOC.read_text(encoding="utf-8"), re.S)
    assert code is not None
    source = tmp_path / "my_segmenter.py"
    source.write_text(code.group(1), encoding="utf-8")
    assert len(code.group(1).splitlines()) <= 32
    result = run_segmenter(release_index, f"{source}:ColourSegmenter", "hri", tmp_path / "run",
                           params={"tolerance": "40"}, progress=False)
    assert result.ok, result.failures
    assert result.run["segmenter"]["params"] == {"tolerance": 40.0, "centre": 0.2}
    assert result.run["segmenter"]["source"] == "file"
    assert len(result.scores) == 24 and result.scores["J"].between(0, 1).all()
