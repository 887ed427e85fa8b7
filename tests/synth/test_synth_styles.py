"""World styles (ivos_bench.synth.styles): standard is the old generator byte for byte,
styles are deterministic and draw within their ranges, the held-out styles stay outside
the training style on their held-out fields, camera shake keeps masks exact, and styled
worlds go through `ivos-bench synth` and `ivos-bench index`."""

from __future__ import annotations

import hashlib
import json
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ivos_bench import open_index
from ivos_bench.cli import main
from ivos_bench.index.build import build_index
from ivos_bench.synth import generate
from ivos_bench.synth.presets import PRESETS
from ivos_bench.synth.scenes import render_davis, render_teaching
from ivos_bench.synth.styles import (
    HELD_OUT_FIELDS,
    STYLES,
    WorldStyle,
    get_style,
    natural_field,
    natural_texture,
)
from ivos_bench.synth.world import plan_tasks, plan_teaching
from ivos_bench.synth.writers import render_task_spec, render_teaching_spec

TINY = PRESETS["tiny"]

#: sha256 of files of the tiny raw world (seed 0) written by the generator before world
#: styles existed: the standard style must keep them.
BEFORE_STYLES = {
    "dataset.json": "1f8d003d2110e05e78b422f28ddecaba3246c4c18f0772c19a464344b368e62a",
    "tasks/pouring/human/s01/annotations.json":
        "26409783dcf0b55aa00766e4646c9e6c2556254221adaec5aa862a6b65e7ddf2",
    "tasks/stirring/robot/s01/frames/000003.jpg":
        "2bb932e1a519b25e309e9b841aa09572f6f384518c2d7e617ede7569f0c05026",
    "teaching/bottle/bottle1/scale/indoor/annotations.json":
        "c1ec8735a4cb56ea3e6cc43fcab45b04e410b03f9254a8ab98cb97218199b6bd",
    "teaching/bottle/bottle1/translation/daylight/frames/000000.jpg":
        "110f29722c1d1c1ab2e1939d402e4865d5eeecf3b5e46aab2f1841e502d672fd",
    "teaching/mug/mug1/translation/daylight/frames/000000.jpg":
        "7d76e85c2ec70dbfa8905748512938205a4e6af460f4bbcaa09b3e1cbc08a73d",
}


def _digests(root: Path) -> dict[str, str]:
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def styled_worlds(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    base = tmp_path_factory.mktemp("styled")
    out = {}
    for name in ("varied", "heldout-tiles"):
        generate(base / name, "tiny", 0, "raw", progress=False, style=name)
        out[name] = base / name
    return out


def test_standard_is_the_generator_before_styles(tmp_path: Path) -> None:
    generate(tmp_path / "a", "tiny", 0, "raw", progress=False)
    generate(tmp_path / "b", "tiny", 0, "raw", progress=False, style=WorldStyle(name="mine"))
    a, b = _digests(tmp_path / "a"), _digests(tmp_path / "b")
    assert a == b  # every default field: the standard path, whatever the name
    for rel, digest in BEFORE_STYLES.items():
        assert a[rel] == digest, rel
    assert "style" not in json.loads((tmp_path / "a" / "dataset.json").read_text())["generator"]


def test_styles_are_deterministic_and_change_the_pixels(styled_worlds, tmp_path: Path) -> None:
    generate(tmp_path / "v", "tiny", 0, "raw", progress=False, style="varied")
    assert _digests(tmp_path / "v") == _digests(styled_worlds["varied"])
    a = _digests(styled_worlds["varied"])
    b = _digests(styled_worlds["heldout-tiles"])
    frame = "teaching/mug/mug1/translation/daylight/frames/000000.jpg"
    assert a[frame] != b[frame] != BEFORE_STYLES[frame]
    gen = json.loads((styled_worlds["varied"] / "dataset.json").read_text())["generator"]
    assert gen["style"] == {"name": "varied"}
    a1 = render_davis(0, "train000", 2, 60, 80, 1, 90, get_style("varied"))
    a2 = render_davis(0, "train000", 2, 60, 80, 1, 90, get_style("varied"))
    assert all(x.jpeg == y.jpeg for x, y in zip(a1, a2, strict=True))


def _within(v: float, r: tuple[float, float]) -> bool:
    return r[0] - 1e-9 <= v <= r[1] + 1e-9


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), name=st.sampled_from(sorted(STYLES)))
def test_draws_stay_within_the_style_ranges(seed: int, name: str) -> None:
    s = get_style(name)
    look = s.draw(seed, "davis", "train000")
    weights = {"room": s.room, "natural": s.natural, "tiles": s.tiles}
    assert weights[look.family] > 0
    assert _within(look.natural_b, s.natural_b)
    assert _within(look.natural_blobs, (round(s.natural_blobs[0]), round(s.natural_blobs[1])))
    assert all(_within(g, r) for g, r in zip(look.white_balance, s.white_balance, strict=True))
    assert _within(look.exposure, s.exposure) and _within(look.falloff, s.falloff)
    assert (look.noise is None) == (s.noise is None)
    assert look.noise is None or (s.noise is not None and _within(look.noise, s.noise))
    assert _within(look.blur, s.blur) and _within(look.specular, s.specular)
    assert look.jpeg is None or (s.jpeg is not None and _within(look.jpeg, s.jpeg))
    assert _within(look.clutter, (round(s.clutter[0]), round(s.clutter[1])))
    assert _within(look.shake, s.shake)
    off = look.offsets(30)
    assert off.dtype.kind == "i" and np.abs(off).max() <= look.shake
    assert look.shake == 0 or look.shake < s.pad
    if look.skin is not None:
        assert s.skin is not None
    if look.sleeve is not None:
        assert s.sleeve is not None and all(_within(c, s.sleeve) for c in look.sleeve)


def _interval(style: WorldStyle, field: str) -> tuple[float, float]:
    if field in ("room", "natural", "tiles"):
        w = getattr(style, field)
        return (1.0, 1.0) if w > 0 else (0.0, 0.0)  # used or not
    if field.startswith("white_balance["):
        return style.white_balance["rgb".index(field[-2])]
    r = getattr(style, field)
    assert r is not None, field
    return (float(r[0]), float(r[1]))


@pytest.mark.parametrize("held", sorted(HELD_OUT_FIELDS))
def test_held_out_styles_stay_outside_the_training_style(held: str) -> None:
    """Fails when someone widens ``varied`` (what MotAdapt trains on) into a held-out
    style's held-out fields."""
    train = get_style("varied")
    for field in HELD_OUT_FIELDS[held]:
        lo_h, hi_h = _interval(get_style(held), field)
        lo_t, hi_t = _interval(train, field)
        assert hi_h < lo_t or lo_h > hi_t, (held, field, (lo_h, hi_h), (lo_t, hi_t))


def test_camera_shake_moves_everything_and_masks_stay_exact() -> None:
    """With shake, each frame's masks are the still frame's masks translated by the
    frame's offset (polygons move before rasterisation: nothing is resampled)."""
    shaky = replace(get_style("varied"), name="shaky", shake=(5.0, 5.0))
    still = replace(shaky, shake=(0.0, 0.0))
    key = ("teaching", "mug1", "translation", "daylight")
    offsets = shaky.draw(0, *key).offsets(6)
    assert np.abs(offsets).max() > 0
    args = (0, "mug", "mug1", "translation", "daylight", 6, 120, 160, [("bowl", "bowl1")], 90)
    a = render_teaching(*args, style=shaky)
    b = render_teaching(*args, style=still)
    for fa, fb, (dx, dy) in zip(a, b, offsets, strict=True):
        for oa, ob in zip(fa.objects, fb.objects, strict=True):
            moved = np.zeros_like(ob.mask)
            src = ob.mask[max(0, -dy):120 - max(0, dy), max(0, -dx):160 - max(0, dx)]
            moved[max(0, dy):max(0, dy) + src.shape[0], max(0, dx):max(0, dx) + src.shape[1]] = src
            inside = np.ones_like(moved)
            inside[:abs(dy) + 1], inside[-abs(dy) - 1:] = False, False
            inside[:, :abs(dx) + 1], inside[:, -abs(dx) - 1:] = False, False
            np.testing.assert_array_equal(oa.mask & inside, moved & inside)


def test_the_index_reads_styled_worlds_with_exact_masks(styled_worlds, tmp_path: Path) -> None:
    """The VIA polygons of a styled (shaking) world rasterise to the rendered masks."""
    for name, root in styled_worlds.items():
        build_index(root, tmp_path / name, progress=False)
        idx = open_index(tmp_path / name)
        assert idx.info.layout == "raw"
        assert len(idx.sequences()) == len(plan_teaching(TINY, 0)) + len(plan_tasks(TINY, 0))
        spec = plan_teaching(TINY, 0)[0]
        frames = render_teaching_spec(spec, TINY, 0, get_style(name))
        for i in range(len(frames)):
            obj = next(o for o in frames[i].objects if o.role == "object")
            np.testing.assert_array_equal(idx.instance_mask(spec.path, i, spec.instance),
                                          obj.mask)
        tspec = next(t for t in plan_tasks(TINY, 0) if t.actor == "human")
        out = render_task_spec(tspec, TINY, 0, get_style(name))
        obj = next(o for o in out.frames[2].objects if o.instance == tspec.manipulated)
        np.testing.assert_array_equal(idx.instance_mask(tspec.path, 2, tspec.manipulated),
                                      obj.mask)


def _spectral_slope(img: np.ndarray) -> float:
    """Slope of log power vs log frequency of the radially averaged power spectrum."""
    h, w = img.shape
    p = np.abs(np.fft.fft2(img - img.mean())) ** 2
    fy, fx = np.meshgrid(np.fft.fftfreq(h), np.fft.fftfreq(w), indexing="ij")
    f = np.hypot(fx, fy)
    bins = np.geomspace(4 / min(h, w), 0.4, 16)
    k = np.digitize(f, bins)
    fc = [f[k == i].mean() for i in range(1, len(bins))]
    pc = [p[k == i].mean() for i in range(1, len(bins))]
    return float(np.polyfit(np.log(fc), np.log(pc), 1)[0])


@pytest.mark.parametrize("b", [1.6, 2.1, 2.6, 3.3])
def test_natural_texture_has_its_spectral_slope(b: float) -> None:
    rng = np.random.default_rng(3)
    assert abs(-_spectral_slope(natural_field(rng, 256, 256, b)) - b) < 0.15
    tex = natural_texture(np.random.default_rng(4), 256, 256, b)
    lum = tex.mean(axis=2)
    assert abs(-_spectral_slope(lum) - b) < 0.25
    assert tex.min() >= 0 and tex.max() <= 255


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"exposure": (1.2, 1.0)}, "exposure"), ({"noise": (-1.0, 2.0)}, "noise"),
    ({"tiles": -1.0}, "tiles"), ({"room": 0.0}, "room/natural/tiles"),
    ({"white_balance": ((1.0, 1.0), (1.0, 9.0), (1.0, 1.0))}, "white_balance[g]"),
    ({"stripes": 1.5}, "stripes"), ({"jpeg": (0, 50)}, "jpeg"), ({"shake": (1.0,)}, "shake"),
    ({"name": ""}, "name"), ({"natural_b": (0.1, 2.0)}, "natural_b"),
])
def test_validation_names_the_field(kwargs: dict[str, object], field: str) -> None:
    with pytest.raises(ValueError, match=re.escape(f"WorldStyle.{field}")):
        WorldStyle(**kwargs)  # type: ignore[arg-type]


def test_unknown_style_lists_the_known_ones() -> None:
    with pytest.raises(KeyError, match="varied"):
        get_style("nope")


def _run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as exc:
        main(args)
    out = capsys.readouterr()
    return int(exc.value.code or 0), out.out, out.err


def test_synth_style_heldout_dim_then_index(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    world = tmp_path / "w"
    code, stdout, err = _run(["synth", str(world), "--preset", "tiny", "--style", "heldout-dim"],
                             capsys)
    assert code == 0, err
    assert "style heldout-dim" in stdout
    meta = json.loads((world / "dataset.json").read_text())
    assert meta["generator"]["style"] == {"name": "heldout-dim"}
    code, _, err = _run(["index", str(world), "-o", str(tmp_path / "i")], capsys)
    assert code == 0, err
    assert len(open_index(tmp_path / "i").sequences()) > 0
    code, stdout, _ = _run(["synth", "--help"], capsys)
    assert code == 0 and "heldout-tiles" in stdout and "never train" in stdout
    code, _, err = _run(["synth", str(tmp_path / "x"), "--style", "nope"], capsys)
    assert code != 0 and "nope" in err


def test_the_style_applies_to_the_davis_and_release_layouts(tmp_path: Path) -> None:
    for layout in ("davis", "release"):
        generate(tmp_path / f"s-{layout}", "tiny", 0, layout, progress=False)
        generate(tmp_path / f"v-{layout}", "tiny", 0, layout, progress=False, style="varied")
        s, v = _digests(tmp_path / f"s-{layout}"), _digests(tmp_path / f"v-{layout}")
        jpgs = [k for k in s if k.endswith(".jpg")]
        assert jpgs and all(s[k] != v[k] for k in jpgs)
        assert "synth-style.json" in v and "synth-style.json" not in s
        build_index(tmp_path / f"v-{layout}", tmp_path / f"i-{layout}", progress=False)
        assert int(open_index(tmp_path / f"i-{layout}").sequences()["num_annotated"].sum()) > 0
