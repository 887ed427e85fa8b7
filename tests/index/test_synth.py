"""The index on the synthetic world (``ivos-bench synth --preset tiny``) in all layouts."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from ivos_bench.cli import main
from ivos_bench.index.api import open_index
from ivos_bench.index.build import build_index
from ivos_bench.index.protocols import plan

pytestmark = pytest.mark.skipif(importlib.util.find_spec("ivos_bench.cli.synth") is None,
                                reason="synth verb not available")


@pytest.fixture(scope="module")
def worlds(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("synth")
    out = {}
    for layout in ("raw", "release", "davis"):
        with pytest.raises(SystemExit) as exc:
            main(["synth", str(d / layout), "--preset", "tiny", "--layout", layout])
        assert exc.value.code in (0, None)
        build_index(d / layout, d / f"idx-{layout}")
        out[layout] = d / f"idx-{layout}"
    return out


def test_raw_regions_rasterize_to_the_release_masks_of_the_same_world(
        worlds: dict[str, Path]) -> None:
    raw, rel = open_index(worlds["raw"]), open_index(worlds["release"])
    pairs = 0
    for seq in rel.sequences(setting="teaching").to_dict("records"):
        folder = str(seq["sequence_id"]).split("/")[0].lower()
        inst = seq["instance"]
        cands = raw.sequence_ids(instance=inst, transformation=folder, illumination="daylight")
        if not cands:
            continue
        for fi in rel.frames(sequence=seq["sequence_id"]).query("annotated").frame_index:
            a = raw.instance_mask(cands[0], int(fi), inst)
            b = rel.mask(seq["sequence_id"], int(fi)) == 1
            assert a.any()
            np.testing.assert_array_equal(a, b)
            pairs += 1
    assert pairs > 0


def test_every_layout_plans_and_masks(worlds: dict[str, Path]) -> None:
    for layout, path in worlds.items():
        idx = open_index(path)
        units = plan(idx, "unsupervised")
        assert len(units) == len(idx.sequences()), layout
        for u in units:
            ev = u.evaluations[0]
            labels = idx.mask(ev.sequence_id, ev.frame_indices[0])
            present = set(np.unique(labels).tolist()) - {0, 255}
            assert present <= set(idx.objects(sequence=ev.sequence_id).object_id)
        if layout != "davis":
            hri = plan(idx, "hri")
            assert hri and all(u.evaluations for u in hri)
            assert {s for u in hri for s in (e.split for e in u.evaluations)} >= {"tasks"}


def test_robot_trajectory_samples_cover_every_frame(worlds: dict[str, Path]) -> None:
    idx = open_index(worlds["raw"])
    robot = idx.sequence_ids(actor="robot")
    assert robot
    for sid in robot:
        t = idx.trajectories(sequence=sid)
        samples = t[t.kind == "sample"]
        assert list(samples.frame_index) == list(idx.frames(sequence=sid).frame_index)
        assert (t.kind == "waypoint").sum() >= 2
