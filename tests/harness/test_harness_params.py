"""--param parsing and validation against a typed Config."""

from __future__ import annotations

import dataclasses

import pytest
from harness_data import plugin
from hypothesis import given
from hypothesis import strategies as st

from ivos_bench.errors import IvosError
from ivos_bench.harness.discovery import resolve
from ivos_bench.harness.params import build_config, config_to_json, parse_param_args


@pytest.fixture(scope="module")
def typed() -> type:
    return resolve(plugin("Typed")).cls.Config


def test_text_values_of_every_supported_type(typed: type) -> None:
    raw = parse_param_args(["threshold=0.25", "steps=7", "flip=yes", "label=a=b", "preset=b",
                            "mode=slow", "size=4,5", "scales=(0.5, 1, 2)", "limit=none",
                            "note="])
    cfg = build_config(typed, raw)
    assert (cfg.threshold, cfg.steps, cfg.flip) == (0.25, 7, True)
    assert (cfg.label, cfg.preset) == ("a=b", "b")
    assert cfg.mode.value == "slow" and cfg.size == (4, 5) and cfg.scales == (0.5, 1.0, 2.0)
    assert cfg.limit is None and cfg.note == ""
    assert build_config(typed, {"limit": "12", "mode": "FAST"}).limit == 12


def test_defaults_when_nothing_is_given(typed: type) -> None:
    assert build_config(typed, None) == typed()


@pytest.mark.parametrize(("arg", "expected"), [
    ("steps=1.5", "steps='1.5'.*expected an int"),
    ("threshold=abc", "expected a float"),
    ("threshold=nan", "NaN"),
    ("flip=maybe", "expected a bool"),
    ("preset=c", "one of 'a', 'b'"),
    ("mode=medium", "one of 'fast', 'slow'"),
    ("size=1,2,3", "expected 2 comma-separated values"),
    ("limit=x", "int or none"),
])
def test_bad_values_name_the_key_and_list_valid_keys(typed: type, arg: str, expected: str) -> None:
    with pytest.raises(IvosError, match=expected) as err:
        build_config(typed, parse_param_args([arg]), "typed")
    assert "valid: threshold (float, default 0.5); steps (int, default 3)" in str(err.value)
    assert "for segmenter typed" in str(err.value)


def test_unknown_key_lists_valid_keys_and_types(typed: type) -> None:
    with pytest.raises(IvosError, match=r"unknown parameter\(s\) thresh; valid: threshold "
                                        r"\(float.*mode \(one of 'fast', 'slow'"):
        build_config(typed, {"thresh": "1"})


def test_a_config_without_fields_refuses_any_param() -> None:
    cls = resolve("all-foreground").cls
    with pytest.raises(IvosError, match="takes no parameters"):
        build_config(cls.Config, {"x": "1"})


@pytest.mark.parametrize("args", [["novalue"], ["=3"], ["a=1", "a=2"]])
def test_malformed_param_arguments(args: list[str]) -> None:
    with pytest.raises(IvosError, match="--param"):
        parse_param_args(args)


def test_python_values_are_validated_not_coerced_silently(typed: type) -> None:
    assert build_config(typed, {"threshold": 1, "size": [1, 2]}).threshold == 1.0
    with pytest.raises(IvosError, match="expected an int"):
        build_config(typed, {"steps": True})
    with pytest.raises(IvosError, match="expected a str"):
        build_config(typed, {"label": 3})


def test_post_init_errors_become_ivos_errors() -> None:
    cls = resolve("motion").cls
    with pytest.raises(IvosError, match="threshold must be in"):
        build_config(cls.Config, {"threshold": "2"})
    with pytest.raises(IvosError, match="min_motion must be > 0"):
        build_config(cls.Config, {"min_motion": "0"})
    with pytest.raises(IvosError, match="one of 'ultrafast', 'fast', 'medium'"):
        build_config(cls.Config, {"preset": "slowest"})


@given(threshold=st.floats(allow_nan=False, allow_infinity=False, width=64),
       steps=st.integers(-10**12, 10**12), flip=st.booleans(),
       label=st.text(alphabet=st.characters(blacklist_categories=("Cs",)), max_size=20),
       size=st.tuples(st.integers(-1000, 1000), st.integers(-1000, 1000)),
       limit=st.one_of(st.none(), st.integers(0, 10**6)))
def test_json_round_trip_and_text_round_trip(threshold: float, steps: int, flip: bool,
                                             label: str, size: tuple[int, int],
                                             limit: int | None) -> None:
    typed = resolve(plugin("Typed")).cls.Config
    cfg = dataclasses.replace(typed(), threshold=threshold, steps=steps, flip=flip, label=label,
                              size=size, limit=limit)
    assert build_config(typed, config_to_json(cfg)) == cfg
    text = {"threshold": repr(threshold), "steps": str(steps), "flip": str(flip).lower(),
            "size": f"{size[0]},{size[1]}", "limit": "none" if limit is None else str(limit)}
    assert build_config(typed, {**text, "label": label}) == cfg
