"""The presets' promises: ``train`` is ``small`` with four times its DAVIS videos (what the
bundled MotAdapt weights are trained on, docs/motadapt.md)."""

from __future__ import annotations

import dataclasses

from ivos_bench.synth.presets import get_preset
from ivos_bench.synth.world import plan_davis, plan_tasks, plan_teaching
from ivos_bench.vocab import SYNTH_PRESETS


def test_train_is_small_with_four_times_its_davis_videos() -> None:
    small, train = get_preset("small"), get_preset("train")
    assert train.davis_train == 4 * small.davis_train
    differing = {f.name for f in dataclasses.fields(small)
                 if getattr(small, f.name) != getattr(train, f.name)}
    assert differing == {"name", "davis_train"}
    # the same raw world, and the DAVIS videos of small among train's, named alike
    assert plan_teaching(small, 0) == plan_teaching(train, 0)
    assert plan_tasks(small, 0) == plan_tasks(train, 0)
    names = {d.name for d in plan_davis(train, 0)}
    assert {d.name for d in plan_davis(small, 0) if d.split == "train"} <= names
    assert sum(d.split == "train" for d in plan_davis(train, 0)) == 160


def test_every_preset_is_offered_by_the_cli_vocabulary() -> None:
    for name in SYNTH_PRESETS:
        assert get_preset(name).name == name
