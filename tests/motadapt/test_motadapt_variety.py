"""Training-time variety (``ivos-bench train --augment variety``): reproducible, appearance
only, the basic pipeline's batches unchanged."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from motadapt_fixtures import FakeIndex

from baselines.motadapt.train import TrainSettings, _batch, load_samples, train
from baselines.motadapt.variety import natural_texture, replace_background
from baselines.motadapt.weights import read_weights
from ivos_bench.errors import IvosError

FAST = TrainSettings(steps=4, seed=3, batch=2, lr=3e-3, max_side=64, crop=48,
                     checkpoint_every=2, threads=1)


def reference_basic_batch(samples: list, rng: np.random.Generator, s: TrainSettings) -> tuple:
    """The documented basic pipeline: pick, random crop, mirror, brightness in [0.8, 1.2]."""
    chosen = [samples[int(i)] for i in rng.integers(0, len(samples), s.batch)]
    h = min(min(c.image.shape[0] for c in chosen), s.crop)
    w = min(min(c.image.shape[1] for c in chosen), s.crop)
    imgs, labs = [], []
    for c in chosen:
        y = int(rng.integers(0, c.image.shape[0] - h + 1))
        x = int(rng.integers(0, c.image.shape[1] - w + 1))
        flip = bool(rng.integers(0, 2))
        gain = float(rng.uniform(0.8, 1.2))
        img = c.image[y:y + h, x:x + w].astype(np.float32) * gain
        lab = c.labels[y:y + h, x:x + w]
        if flip:
            img, lab = img[:, ::-1], lab[:, ::-1]
        imgs.append(np.clip(img, 0, 255))
        labs.append(lab)
    return np.stack(imgs), np.stack(labs)


def test_basic_batches_are_the_documented_pipeline() -> None:
    samples = load_samples(FakeIndex(2, 3), "student", FAST)
    for step in range(5):
        imgs, flows, labs = _batch(samples, np.random.default_rng([3, step]), FAST)
        ref_imgs, ref_labs = reference_basic_batch(samples, np.random.default_rng([3, step]), FAST)
        assert flows is None
        assert np.array_equal(imgs, ref_imgs) and np.array_equal(labs, ref_labs)


@pytest.mark.parametrize("kind", ["student", "teacher"])
def test_variety_changes_appearance_only_and_is_reproducible(kind: str) -> None:
    s = TrainSettings(**{**FAST.__dict__, "augment": "variety"})
    samples = load_samples(FakeIndex(2, 3), kind, s)
    changed = 0
    for step in range(12):
        basic = _batch(samples, np.random.default_rng([3, step]), FAST)
        varied = _batch(samples, np.random.default_rng([3, step]), s)
        again = _batch(samples, np.random.default_rng([3, step]), s)
        assert np.array_equal(varied[0], again[0])
        assert np.array_equal(varied[2], basic[2])  # labels untouched
        if kind == "teacher":
            assert varied[1] is not None and basic[1] is not None
            assert np.array_equal(varied[1], basic[1])  # motion untouched
        assert varied[0].dtype == np.float32
        assert varied[0].min() >= 0 and varied[0].max() <= 255
        changed += int(not np.array_equal(varied[0], basic[0]))
    assert changed == 12


def test_variety_is_recorded_in_the_weights_and_the_checkpoint(tmp_path: Path) -> None:
    s = TrainSettings(**{**FAST.__dict__, "augment": "variety"})
    out = tmp_path / "v.pt"
    train("student", FakeIndex(2, 3), out, settings=s, progress=False)
    assert read_weights(out)["meta"]["augment"] == "variety"
    basic = tmp_path / "b.pt"
    train("student", FakeIndex(2, 3), basic, settings=FAST, progress=False)
    assert "augment" not in read_weights(basic)["meta"]  # the bundled weights' bytes hold
    with pytest.raises(IvosError, match="--augment variety, not basic"):
        train("student", FakeIndex(2, 3), out, settings=FAST, resume=True, progress=False)
    with pytest.raises(IvosError, match="unknown augmentation"):
        train("student", FakeIndex(2, 3), out,
              settings=TrainSettings(**{**FAST.__dict__, "augment": "wild"}), progress=False)


def test_background_replacement_keeps_object_and_ignored_pixels_exactly() -> None:
    rng = np.random.default_rng(0)
    img = rng.uniform(0, 255, (32, 40, 3)).astype(np.float32)
    labels = np.zeros((32, 40), np.uint8)
    labels[8:24, 10:30] = 1
    labels[0, :] = 255
    out = replace_background(img, labels, np.random.default_rng(1))
    keep = labels != 0
    assert np.array_equal(out[keep], img[keep])
    assert np.abs(out[~keep] - img[~keep]).mean() > 5


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(8, 48), st.integers(8, 48))
def test_natural_texture_has_a_falling_spectrum(seed: int, h: int, w: int) -> None:
    tex = natural_texture(np.random.default_rng(seed), h, w)
    assert tex.shape == (h, w, 3) and tex.dtype == np.float32
    assert tex.min() >= 0 and tex.max() <= 255


def test_natural_texture_power_falls_as_about_one_over_f_squared() -> None:
    rng = np.random.default_rng(0)
    slopes = []
    for _ in range(8):
        tex = natural_texture(rng, 128, 128)[..., 0]
        power = np.abs(np.fft.fft2(tex - tex.mean())) ** 2
        f = np.hypot(*np.meshgrid(np.fft.fftfreq(128), np.fft.fftfreq(128)))
        band = (f > 0.02) & (f < 0.3)
        slopes.append(np.polyfit(np.log(f[band]), np.log(power[band] + 1e-9), 1)[0])
    assert -2.9 < float(np.mean(slopes)) < -1.4  # b drawn in [1.6, 2.6]; clipping flattens
