"""Every place that names a protocol, layout, executor, preset or score agrees with
``ivos_bench.vocab``, the one place they are defined."""

from __future__ import annotations

import json
from pathlib import Path

import click
import pandas as pd
import pytest

from ivos_bench import vocab
from ivos_bench.cli import VERBS, cli
from ivos_bench.resources import data_dir
from ivos_bench.vocab import PROTOCOLS, SCORE_KEYS, SCORES

ROOT = Path(__file__).resolve().parents[1]


def _choices(verb: str, option: str) -> tuple[str, ...]:
    ctx = click.Context(cli)
    command = cli.get_command(ctx, verb)
    assert command is not None
    for param in command.params:
        if param.name == option:
            assert isinstance(param.type, click.Choice)
            return tuple(param.type.choices)
    raise AssertionError(f"{verb} has no option {option}")


@pytest.mark.parametrize(("verb", "option", "expected"), [
    ("run", "protocol", vocab.PROTOCOLS), ("evaluate", "protocol", vocab.PROTOCOLS),
    ("run", "executor", vocab.EXECUTORS), ("index", "layout", vocab.LAYOUTS),
    ("synth", "layout", vocab.LAYOUTS), ("synth", "preset", vocab.SYNTH_PRESETS),
    ("synth", "style", vocab.SYNTH_STYLES),
    ("demo", "preset", vocab.DEMO_PRESETS), ("convert", "to", vocab.CONVERT_TARGETS),
    ("export", "to", vocab.EXPORT_FORMATS), ("synth", "via_format", vocab.VIA_FORMATS),
    ("synth", "via_version", tuple(str(v) for v in vocab.VIA_VERSIONS)),
    ("evaluate", "names", vocab.RESULT_NAMES), ("export", "davis_frames", vocab.DAVIS_FRAMES),
])
def test_cli_choices_are_the_vocabulary(verb: str, option: str,
                                        expected: tuple[str, ...]) -> None:
    assert verb in VERBS
    assert _choices(verb, option) == expected


def test_leaderboard_metric_choice_is_every_score_key() -> None:
    ctx = click.Context(cli)
    group = cli.get_command(ctx, "leaderboard")
    assert isinstance(group, click.Group)
    show = group.get_command(ctx, "show")
    assert show is not None
    metric = next(p for p in show.params if p.name == "metric")
    assert isinstance(metric.type, click.Choice)
    assert tuple(metric.type.choices) == SCORE_KEYS


def test_protocols_file_and_frame_rules_define_every_protocol() -> None:
    from ivos_bench.index.protocols import FRAME_RULES, load_protocols
    from ivos_bench.leaderboard.ranking import PRIMARY

    assert tuple(load_protocols()) == PROTOCOLS
    assert tuple(FRAME_RULES) == PROTOCOLS
    assert tuple(PRIMARY) == PROTOCOLS
    assert all(set(prefs) <= set(SCORE_KEYS) for prefs in PRIMARY.values())


def test_every_export_format_has_its_exporter() -> None:
    from ivos_bench.index.export import EXPORTERS

    assert tuple(EXPORTERS) == vocab.EXPORT_FORMATS


def test_synth_presets_are_the_vocabulary() -> None:
    from ivos_bench.synth.presets import PRESETS

    assert tuple(PRESETS) == vocab.SYNTH_PRESETS
    assert set(vocab.DEMO_PRESETS) <= set(vocab.SYNTH_PRESETS)


def test_synth_styles_are_the_vocabulary() -> None:
    from ivos_bench.synth.styles import STYLE_HELP, STYLES

    assert tuple(STYLES) == vocab.SYNTH_STYLES == tuple(STYLE_HELP)


def test_shipped_json_schema_lists_every_score_key_with_its_range() -> None:
    schema = json.loads((data_dir("leaderboard") / "schema.json").read_text())
    props = schema["properties"]["scores"]["additionalProperties"]["properties"]
    assert tuple(props) == SCORE_KEYS
    for s in SCORES:
        assert props[s.key]["$ref"] == ("#/$defs/decay" if s.signed else "#/$defs/percent")


def test_global_table_columns_come_from_the_metric_registry() -> None:
    from ivos_bench.evaluate import GLOBAL_COLUMNS
    from ivos_bench.evaluate.aggregate import METRICS, SUMMARY_COLUMNS

    # the order davis2017-evaluation and our written CSVs use, pinned
    assert GLOBAL_COLUMNS == ["Split", "Sequences", "Objects", "Frames", "J&F-Mean", "J-Mean",
                              "J-Recall", "J-Decay", "F-Mean", "F-Recall", "F-Decay", "mIoU",
                              "FBMS-Precision", "FBMS-Recall", "FBMS-F"]
    shown = [c for c in GLOBAL_COLUMNS if c not in ("FBMS-Precision", "FBMS-Recall")]
    assert shown == SUMMARY_COLUMNS
    assert sorted(f.key for m in METRICS for f in m.fields) == sorted(SCORE_KEYS)


def _scores() -> pd.DataFrame:
    from ivos_bench.evaluate import sort_scores

    rows = [{"sequence_id": "s", "split": "val", "frame_index": i, "name": f"{i:05d}",
             "object_id": 1, "instance": None, "J": j, "F": j / 2, "F_precision": 0.5,
             "F_recall": 0.5, "region_precision": 0.25, "region_recall": 0.75}
            for i, j in enumerate([1.0, 0.8, 0.6, 0.4])]
    return sort_scores(pd.DataFrame(rows))


@pytest.mark.parametrize("protocol", PROTOCOLS)
def test_leaderboard_records_the_keys_each_protocol_declares(protocol: str) -> None:
    from ivos_bench.leaderboard.from_run import split_scores

    got = split_scores(_scores(), protocol)
    assert list(got) == ["val"]
    assert list(got["val"]) == [s.key for s in SCORES if protocol in s.protocols]
    assert got["val"]["mIoU"] == pytest.approx(70.0)
    if protocol == "unsupervised":
        assert got["val"]["F"] == pytest.approx(100 * 2 * 0.25 * 0.75 / (0.25 + 0.75))


def test_score_key_lookup_names_the_known_keys() -> None:
    assert vocab.score_key("J-Decay").lower_is_better
    with pytest.raises(KeyError, match="known: mIoU"):
        vocab.score_key("Dice")
