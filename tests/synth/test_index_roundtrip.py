"""The synthetic world through the project's own loaders and index: what a user gets back
from `ivos-bench index` is the rendered ground truth."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from ivos_bench import open_index
from ivos_bench.index.build import build_index
from ivos_bench.synth.presets import PRESETS
from ivos_bench.synth.world import plan_tasks, plan_teaching
from ivos_bench.synth.writers import render_task_spec, render_teaching_spec

TINY = PRESETS["tiny"]


def test_index_of_the_raw_world_returns_the_rendered_masks_and_frames(
        tiny_worlds, tmp_path: Path) -> None:
    build_index(tiny_worlds["raw"], tmp_path / "idx", progress=False)
    idx = open_index(tmp_path / "idx")
    assert idx.info.layout == "raw"
    seqs = idx.sequences()
    assert len(seqs) == len(plan_teaching(TINY, 0)) + len(plan_tasks(TINY, 0))
    spec = plan_teaching(TINY, 0)[0]
    frames = render_teaching_spec(spec, TINY, 0)
    for i in (0, len(frames) - 1):
        obj = next(o for o in frames[i].objects if o.role == "object")
        np.testing.assert_array_equal(idx.instance_mask(spec.path, i, spec.instance), obj.mask)
        img = idx.image(spec.path, i)
        decoded = cv2.imdecode(np.frombuffer(frames[i].jpeg, np.uint8), cv2.IMREAD_COLOR)
        assert img.shape == frames[i].image.shape
        assert np.abs(img.astype(int) - decoded[..., ::-1]).mean() < 1  # RGB, decoder noise
    tspec = next(t for t in plan_tasks(TINY, 0) if t.actor == "robot")
    out = render_task_spec(tspec, TINY, 0)
    obj = next(o for o in out.frames[2].objects if o.instance == tspec.manipulated)
    np.testing.assert_array_equal(idx.instance_mask(tspec.path, 2, tspec.manipulated), obj.mask)
    traj = idx.trajectories(sequence=tspec.path)
    assert len(traj) > 0


def test_index_of_the_release_and_davis_worlds(tiny_worlds, tmp_path: Path) -> None:
    for layout in ("release", "davis"):
        build_index(tiny_worlds[layout], tmp_path / layout, progress=False)
        idx = open_index(tmp_path / layout)
        assert idx.info.layout == layout
        assert int(idx.sequences()["num_annotated"].sum()) > 0
