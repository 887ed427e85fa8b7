"""VIA <-> VIA round trips keep every region and attribute; no input crashes the reader."""

from __future__ import annotations

import contextlib
import json
import random
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ivos_bench.annotations import (
    Region,
    Shape,
    ShapeKind,
    ViaFile,
    ViaProject,
    read_via,
    render_via,
)
from ivos_bench.annotations.via_read import parse_via
from ivos_bench.errors import IvosError

EXAMPLES = Path(__file__).resolve().parents[2] / "annotations" / "examples"
num = st.one_of(st.integers(-50, 900).map(float),
                st.floats(-50, 900, allow_nan=False).map(lambda v: round(v, 3)))
pos = st.one_of(st.integers(1, 300).map(float), st.floats(0.5, 300).map(lambda v: round(v, 3)))


def _pts(n_min: int, n_max: int | None = None) -> st.SearchStrategy[np.ndarray]:
    return st.lists(st.tuples(num, num), min_size=n_min, max_size=n_max or n_min).map(
        lambda p: np.array(p, dtype=np.float64).reshape(-1, 2))


shapes12 = st.one_of(
    _pts(3, 12).map(lambda p: Shape(ShapeKind.POLYGON, p)),
    _pts(2, 6).map(lambda p: Shape(ShapeKind.POLYLINE, p)),
    st.tuples(num, num, pos, pos).map(lambda v: Shape(ShapeKind.RECT, params=dict(
        zip(("x", "y", "width", "height"), v, strict=True)))),
    st.tuples(num, num, pos).map(lambda v: Shape(ShapeKind.CIRCLE, params=dict(
        zip(("cx", "cy", "r"), v, strict=True)))),
    st.tuples(num, num, pos, pos, st.floats(-3, 3).map(lambda v: round(v, 4))).map(
        lambda v: Shape(ShapeKind.ELLIPSE, params=dict(
            zip(("cx", "cy", "rx", "ry", "theta"), v, strict=True)))),
    st.tuples(num, num).map(lambda v: Shape(ShapeKind.POINT, np.array([v]),
                                            {"cx": v[0], "cy": v[1]})),
)
shapes3 = st.one_of(
    shapes12,
    _pts(2).map(lambda p: Shape(ShapeKind.LINE, p)),
    _pts(4).map(lambda p: Shape(ShapeKind.EXTREME_RECT, p)),
    _pts(3).map(lambda p: Shape(ShapeKind.EXTREME_CIRCLE, p)),
)
text = st.text(st.characters(codec="utf-8", exclude_categories=("Cs", "Cc")), max_size=8)
attrs = st.fixed_dictionaries(
    {}, optional={"category": st.sampled_from(["bottle", "mug", "apple", "", "Bottle "]),
                  "instance": text, "role": st.sampled_from(["object", "human", "distractor"]),
                  "note": text,
                  "flags": st.dictionaries(st.sampled_from(["occluded", "blurred"]),
                                           st.just(True), min_size=1)})


def _project(draw, shape_strategy, with_sizes: bool) -> ViaProject:
    names = draw(st.lists(st.from_regex(r"[0-9]{6}\.(jpg|png)", fullmatch=True),
                          min_size=1, max_size=3, unique=True))
    files = [ViaFile(n, draw(st.integers(0, 10**6)) if with_sizes else None,
                     draw(st.fixed_dictionaries({}, optional={"caption": text})))
             for n in names]
    regions = []
    for n in names:
        for i in range(draw(st.integers(0, 3))):
            a = draw(attrs)
            regions.append(Region(n, draw(shape_strategy), i, a))
    return ViaProject(2, "project", files, regions)


@st.composite
def projects12(draw):
    return _project(draw, shapes12, with_sizes=True)


@st.composite
def projects3(draw):
    return _project(draw, shapes3, with_sizes=False)


def _key(p: ViaProject) -> list:
    return [(r.file, r.index, r.shape, r.attributes) for r in p.regions]


def _reread(tmp: Path, text: str) -> ViaProject:
    return parse_via(tmp / "x", text=text)


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                  HealthCheck.function_scoped_fixture])
@given(projects12(), st.sampled_from([(1, "json", None), (2, "json", "project"),
                                      (2, "json", "export"), (1, "csv", None), (2, "csv", None),
                                      (3, "json", None), (3, "csv", None)]))
def test_via12_projects_survive_every_format(tmp_path, project, fmt):
    version, kind, variant = fmt
    back = _reread(tmp_path, render_via(project, version, kind, variant=variant))
    assert _key(back) == _key(project)
    assert [(r.category, r.instance, r.role) for r in back.regions] == \
        [(r.category, r.instance, r.role) for r in read_via_fields(project)]
    if version != 3:
        assert [(f.name, f.size, f.attributes) for f in back.files] == \
            [(f.name, f.size, f.attributes) for f in project.files]
    elif kind == "json":
        assert [(f.name, f.attributes) for f in back.files] == \
            [(f.name, f.attributes) for f in project.files]


def read_via_fields(p: ViaProject) -> list[Region]:
    """The IVOS fields a reader derives from the attributes (stripped, '' -> None)."""
    from ivos_bench.annotations.via_read import _make_region

    return [_make_region(r.file, r.shape, r.index, r.attributes) for r in p.regions]


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                  HealthCheck.function_scoped_fixture])
@given(projects3(), st.sampled_from(["json", "csv"]))
def test_via3_projects_round_trip_including_via3_only_shapes(tmp_path, project, kind):
    once = render_via(project, 3, kind)
    back = _reread(tmp_path, once)
    assert _key(back) == _key(project)
    if kind == "json":  # (VIA 3 CSV has no rows, so no trace, for files without regions)
        assert render_via(back, 3, kind) == once  # writing it again gives the same bytes


def test_via3_video_round_trip_keeps_times_frames_and_segments(tmp_path):
    p = read_via(EXAMPLES / "via3_video_project.json", fps=30.0)
    for kind in ("json", "csv"):
        back = parse_via(tmp_path / "x", fps=30.0, text=render_via(p, 3, kind))
        assert _key(back) == _key(p)
        assert [(r.frame, r.time) for r in back.regions] == [(r.frame, r.time) for r in p.regions]
        assert back.segments == p.segments


# ------------------------------------------------------------------ fuzz


def _mutations(text: str, rng: random.Random, n: int) -> list[str]:
    out = []
    for _ in range(n):
        chars = list(text)
        for _ in range(rng.randint(1, 4)):
            op = rng.random()
            i = rng.randrange(len(chars)) if chars else 0
            if op < 0.4 and chars:
                del chars[i]
            elif op < 0.7:
                chars.insert(i, rng.choice('{}[]",:0123456789-.e\n#tfn'))
            elif chars:
                chars[i] = rng.choice('{}[]",:0.-9xyz\n')
        out.append("".join(chars))
    return out


def _must_only_raise_ivos(tmp_path: Path, text: str) -> None:
    path = tmp_path / "fuzz"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    for fn in (lambda: read_via(path, fps=25.0), lambda: parse_via(path, issues=[])):
        with contextlib.suppress(IvosError):
            fn()


def test_mutated_examples_only_raise_ivos_errors(tmp_path):
    rng = random.Random(0)
    for f in sorted(EXAMPLES.iterdir()):
        for text in _mutations(f.read_text(), rng, 40):
            _must_only_raise_ivos(tmp_path, text)


json_values = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(-5, 5), st.floats(allow_nan=True),
              st.text(max_size=4)),
    lambda inner: st.one_of(st.lists(inner, max_size=4),
                            st.dictionaries(st.sampled_from(
                                ["name", "x", "y", "z", "xy", "av", "vid", "regions", "filename",
                                 "shape_attributes", "region_attributes", "all_points_x",
                                 "all_points_y", "size", "fid_list", "fname", "1", "metadata",
                                 "file", "view", "attribute", "_via_img_metadata", "type",
                                 "options"]), inner, max_size=5)),
    max_leaves=25)


@settings(max_examples=150, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(json_values)
def test_structurally_random_json_only_raises_ivos_errors(tmp_path, value):
    _must_only_raise_ivos(tmp_path, json.dumps(value))
    _must_only_raise_ivos(tmp_path, json.dumps({"a.jpg1": {"filename": "a.jpg",
                                                           "regions": [value]}}))
    _must_only_raise_ivos(tmp_path, json.dumps({"project": {}, "file": {"1": {"fname": "a"}},
                                                "view": {"1": {"fid_list": ["1"]}},
                                                "metadata": {"1_a": value}}))


@settings(max_examples=100, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.binary(max_size=200))
def test_random_bytes_only_raise_ivos_errors(tmp_path, data):
    path = tmp_path / "bytes"
    path.write_bytes(data)
    with contextlib.suppress(IvosError):
        read_via(path)
