"""Every project output honours the umask (folders 0o777, files 0o666 less it): a world,
its index, an export, a run, its evaluation, a submission zip and a rerun recording, all
written under umask 027 (neither the old private 0o700/0o600 nor the usual 022 modes)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

UMASK = 0o027


def _modes(root: Path) -> dict[str, int]:
    """Path below root's parent -> permission bits, for root and everything in it."""
    paths = [root, *root.rglob("*")] if root.is_dir() else [root]
    return {str(p.relative_to(root.parent)): p.stat().st_mode & 0o777 for p in paths}


def _expected(root: Path) -> dict[str, int]:
    paths = [root, *root.rglob("*")] if root.is_dir() else [root]
    return {str(p.relative_to(root.parent)): (0o777 if p.is_dir() else 0o666) & ~UMASK
            for p in paths}


@pytest.mark.slow
def test_every_output_of_the_pipeline_gets_the_umask_modes(tmp_path: Path) -> None:
    from ivos_bench import open_index
    from ivos_bench.evaluate import evaluate_results
    from ivos_bench.harness import run_segmenter
    from ivos_bench.index.build import build_index
    from ivos_bench.index.export import export
    from ivos_bench.submission import pack_submission
    from ivos_bench.synth import generate
    from ivos_bench.viz import write_recording

    old = os.umask(UMASK)
    try:
        generate(tmp_path / "world", preset="tiny")
        build_index(tmp_path / "world", tmp_path / "index", progress=False)
        idx = open_index(tmp_path / "index")
        export(idx, "davis", tmp_path / "davis")
        run = run_segmenter(tmp_path / "index", "all-foreground", "hri", tmp_path / "run",
                            progress=False)
        assert run.ok
        evaluate_results(idx, tmp_path / "run" / "predictions", "hri").write(tmp_path / "eval")
        pack_submission(tmp_path / "run", tmp_path / "sub.zip")
        write_recording(idx, tmp_path / "view.rrd", {"instance": "bottle1"})
    finally:
        os.umask(old)
    outputs = ["world", "index", "davis", "run", "eval", "sub.zip", "view.rrd"]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(outputs)
    for name in outputs:
        assert _modes(tmp_path / name) == _expected(tmp_path / name), name
