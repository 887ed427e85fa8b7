from __future__ import annotations

from pathlib import Path

import pytest

from ivos_bench.errors import IvosError
from ivos_bench.index.api import Index
from ivos_bench.index.protocols import Evaluation, TeachUnit, plan
from ivos_bench.index.selection import Selection

TASK = "tasks/pouring/robot/s01"
B = "teaching/bottle/bottle1/"


def test_hri_teaches_on_daylight_translation_and_scores_only_the_instance(
        raw_index: Index) -> None:
    units = plan(raw_index, "hri")
    assert [u.instance for u in units] == ["bottle1", "mug1"]
    bottle, mug = units
    assert bottle.teach_sequence_id == B + "translation/daylight"
    assert bottle.teach_frames == (0, 1) and not bottle.masks_given
    assert bottle.evaluations == [  # sorted by sequence id; the taught video is not scored
        Evaluation(TASK, (0, 3, 5), (1,), "tasks"),
        Evaluation(B + "planar_rotation/daylight", (0, 1, 2, 4), (1,), "rotation"),
        Evaluation(B + "scale/indoor", (0, 1, 2, 4), (1,), "scale"),
        Evaluation(B + "translation/indoor", (0, 1, 2, 4), (1,), "translation")]
    # mug1 has only an indoor translation video: taught there, scored in the task as object 2
    assert mug == TeachUnit("mug1", "teaching/mug/mug1/translation/indoor", (0, 1), False,
                            [Evaluation(TASK, (0, 3, 5), (2,), "tasks")])


def test_hri_selection_splits_instances_from_evaluated_sequences(raw_index: Index) -> None:
    units = plan(raw_index, "hri", Selection(split=("scale", "tasks"), instance=("bottle1",)))
    assert len(units) == 1
    assert [e.sequence_id for e in units[0].evaluations] == [TASK, B + "scale/indoor"]
    assert units[0].teach_sequence_id == B + "translation/daylight"
    assert plan(raw_index, "hri", Selection(split=("rotation",), instance=("mug1",))) == []


def test_unsupervised_scores_teach_frames_and_role_objects(raw_index: Index) -> None:
    units = {u.teach_sequence_id: u for u in plan(raw_index, "unsupervised")}
    assert len(units) == 6
    u = units[TASK]
    assert u.instance is None and u.teach_frames == (0, 1) and not u.masks_given
    assert u.evaluations == [Evaluation(TASK, (0, 3, 5), (1,), "tasks")]
    assert units[B + "scale/indoor"].evaluations[0].frame_indices == (0, 1, 2, 4)


def test_semi_supervised_first_annotated_frame_given(raw_index: Index,
                                                    davis_index: Index) -> None:
    u = next(u for u in plan(raw_index, "semi-supervised") if u.teach_sequence_id == TASK)
    assert u.teach_frames == (0,) and u.masks_given and u.instance == "bottle1"
    assert u.evaluations[0].frame_indices == (3, 5)  # raw: the last frame is scored
    d = {u.teach_sequence_id: u for u in plan(davis_index, "semi-supervised")}
    assert d["dogs"].evaluations == [Evaluation("dogs", (1, 2), (1, 2), "val")]  # DAVIS: not 0, 3
    assert d["dogs"].instance is None
    val = plan(davis_index, "semi-supervised", Selection(split=("davis-2017:val",)))
    assert [x.teach_sequence_id for x in val] == ["dogs"]


def test_release_hri_uses_semantic_task_objects(release_index: Index) -> None:
    units = {u.instance: u for u in plan(release_index, "hri")}
    assert set(units) == {"bottle1", "bottle2", "mug1"}
    b2 = units["bottle2"]
    assert b2.teach_sequence_id == "Translation/bottle2"
    assert [(e.sequence_id, e.object_ids) for e in b2.evaluations] == [
        ("Rotation/bottle2", (1,)), ("Scale/bottle2", (1,)), ("Tasks/group1/pour", (1,))]
    assert [e.sequence_id for e in units["bottle1"].evaluations] == [
        "Rotation/bottle1", "Scale/bottle1"]  # bottle1 is in no task mask


def test_unknown_protocol(raw_index: Index, tmp_path: Path) -> None:
    with pytest.raises(IvosError, match="unknown protocol 'fbms'"):
        plan(raw_index, "fbms")
