from __future__ import annotations

import click
import pandas as pd
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from ivos_bench.cli.options import selection_from_kwargs, selection_options
from ivos_bench.errors import IvosError
from ivos_bench.index.selection import Selection, sequence_mask

SEQS = pd.DataFrame({
    "sequence_id": ["teaching/bottle/bottle1/scale/indoor",
                    "teaching/bottle/bottle1/translation/daylight",
                    "teaching/mug/mug1/scale/daylight", "tasks/pouring/robot/s01", "bear"],
    "setting": ["teaching", "teaching", "teaching", "task", "video"],
    "transformation": ["scale", "translation", "scale", None, None],
    "illumination": ["indoor", "daylight", "daylight", None, None],
    "category": ["bottle", "bottle", "mug", None, None],
    "instance": ["bottle1", "bottle1", "mug1", None, None],
    "task": [None, None, None, "pouring", None],
    "actor": [None, None, None, "robot", None],
    "split": ["scale", "translation", "scale", "tasks", "train"],
})
SPLITS = pd.DataFrame({"split_set": ["davis-2016", "davis-2017"], "split": ["val", "train"],
                       "sequence_id": ["bear", "bear"]})


def ids(sel: Selection) -> list[str]:
    return list(SEQS.loc[sequence_mask(SEQS, sel, SPLITS), "sequence_id"])


def test_or_within_and_across_keys() -> None:
    assert ids(Selection(split=("scale",), illumination=("indoor",))) == [SEQS.sequence_id[0]]
    assert ids(Selection(category=("bottle", "mug"), transformation=("scale",))) == [
        SEQS.sequence_id[0], SEQS.sequence_id[2]]
    assert ids(Selection(task=("pouring",), actor=("robot",))) == ["tasks/pouring/robot/s01"]
    assert ids(Selection()) == list(SEQS.sequence_id)


def test_split_matches_split_table_and_qualified_names() -> None:
    assert ids(Selection(split=("val",))) == ["bear"]
    assert ids(Selection(split=("davis-2016:val",))) == ["bear"]
    assert ids(Selection(split=("davis-2016:train",))) == []
    assert ids(Selection(split=("train",))) == ["bear"]


def test_sequence_prefix() -> None:
    assert ids(Selection(sequence=("teaching/bottle/",))) == list(SEQS.sequence_id[:2])
    assert ids(Selection(sequence=("bear",))) == ["bear"]


def test_unknown_key_is_an_error() -> None:
    with pytest.raises(IvosError, match="colour"):
        Selection.from_mapping({"colour": "red"})


@settings(deadline=None)
@given(st.lists(st.sampled_from(["scale", "translation", "tasks", "train", "val"]), max_size=3),
       st.lists(st.sampled_from(["bottle", "mug", "apple"]), max_size=2))
def test_selection_is_intersection_of_single_keys(splits: list[str], cats: list[str]) -> None:
    both = set(ids(Selection(split=tuple(splits), category=tuple(cats))))
    by_split = set(ids(Selection(split=tuple(splits))))
    assert both == by_split & set(ids(Selection(category=tuple(cats))))
    one_by_one: set[str] = set()
    for c in cats:
        one_by_one |= set(ids(Selection(category=(c,))))
    expected = one_by_one if cats else set(SEQS.sequence_id)
    assert set(ids(Selection(category=tuple(cats)))) == expected


def test_cli_options_repeat_and_comma() -> None:
    seen: list[Selection] = []

    @click.command()
    @selection_options
    @click.option("--other")
    def cmd(**kwargs: object) -> None:
        seen.append(selection_from_kwargs(kwargs))  # type: ignore[arg-type]
        assert set(kwargs) == {"other"}

    res = CliRunner().invoke(cmd, ["--split", "scale", "--split", "rotation,tasks",
                                   "--instance", "bottle2", "--other", "x"])
    assert res.exit_code == 0, res.output
    assert seen[0].split == ("scale", "rotation", "tasks")
    assert seen[0].instance == ("bottle2",)
    assert seen[0].describe() == "split=scale,rotation,tasks instance=bottle2"


@settings(deadline=None)
@given(st.dictionaries(st.sampled_from(["setting", "transformation", "category", "actor"]),
                       st.lists(st.sampled_from(["teaching", "task", "scale", "translation",
                                                 "bottle", "mug", "robot"]),
                                min_size=1, max_size=3), max_size=3))
def test_split_rules_select_like_the_selection_language(rule: dict[str, list[str]]) -> None:
    from ivos_bench.index.splits import SplitSet, assign

    rows = [{str(k): v for k, v in r.items()} for r in SEQS.to_dict("records")]
    ss = SplitSet("mine", 1, {"s": [{k: tuple(v) for k, v in rule.items()}]})
    by_rule = {sid for _, _, sid in assign(rows, [ss])}
    assert by_rule == set(ids(Selection.from_mapping(rule)))
