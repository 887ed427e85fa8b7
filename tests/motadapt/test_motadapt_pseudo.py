from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from baselines.motadapt.human import load_human_segmenter, no_human, skin_mask
from baselines.motadapt.pseudo import (
    DAVIS,
    IVOS,
    PseudoParams,
    continuous_target,
    discrete_labels,
    normalise,
    params_for,
    remove_human,
)
from ivos_bench.errors import IvosError


def _blob(h: int = 100, w: int = 100) -> np.ndarray:
    prob = np.full((h, w), 0.2, np.float32)
    prob[40:60, 40:60] = 0.9  # confident square, 20x20
    prob[30:40, 40:60] = 0.6  # uncertain rim above it
    return prob


def test_discrete_labels_positive_eroded_negative_far() -> None:
    labels = discrete_labels(_blob(), PseudoParams(0.8, 3, 20.0))
    pos = labels == 1
    # normalised: 0.9 -> 1, 0.6 -> 0.57, 0.2 -> 0: positives = square eroded by 1 px each side
    assert pos.sum() == 18 * 18
    assert pos[41:59, 41:59].all() and not pos[40, 45]
    # pixel (10, 50) is 30 px above the square: negative; (25, 50) is 15 px: ignored
    assert labels[10, 50] == 0 and labels[25, 50] == 255
    assert labels[35, 50] == 255  # the uncertain rim is ignored
    assert set(np.unique(labels)) <= {0, 1, 255}


def test_davis_settings_leave_more_ignored() -> None:
    prob = np.zeros((400, 400), np.float32)
    prob[190:210, 190:210] = 1.0
    ivos = discrete_labels(prob, IVOS)
    davis = discrete_labels(prob, DAVIS)
    assert (davis == 0).sum() < (ivos == 0).sum()
    assert (davis == 1).sum() == 6 * 6  # 20x20 eroded by 15x15: 20 - 14
    assert davis[0, 0] == 0 and davis[200, 10] == 255  # 180 px away: inside 220
    assert params_for("davis-2016") == DAVIS and params_for("ivos-synth-small") == IVOS


def test_no_confident_pixel_means_all_ignored() -> None:
    assert (discrete_labels(np.full((5, 6), 0.3, np.float32)) == 255).all()


def test_human_removed_before_labelling() -> None:
    prob = _blob()
    human = np.zeros_like(prob, bool)
    human[40:60, 50:60] = True  # the right half of the confident square is a hand
    labels = discrete_labels(remove_human(prob, human))
    assert not (labels[human] == 1).any()
    assert (labels[41:59, 41:48] == 1).all()


def test_human_pixels_are_negatives_even_next_to_the_object() -> None:
    prob = _blob()
    hand = np.zeros_like(prob, bool)
    hand[45:55, 60:66] = True  # a hand touching the confident square's right side
    p = remove_human(prob, hand)
    ignored_near = discrete_labels(p, PseudoParams(0.8, 3, 20.0))
    known = discrete_labels(p, PseudoParams(0.8, 3, 20.0), negative=hand)
    assert (ignored_near[hand] == 255).all()  # within 20 px of the object: ignored
    assert (known[hand] == 0).all()
    assert ((known == ignored_near) | hand).all()  # nothing else changes
    # a human pixel the teacher is confident about is still not a positive
    hand_on_object = np.zeros_like(prob, bool)
    hand_on_object[50:52, 50:52] = True
    lab = discrete_labels(prob, PseudoParams(0.8, 1, 20.0), negative=hand_on_object)
    assert (lab[hand_on_object] == 0).all() and lab[45, 45] == 1
    eroded = discrete_labels(prob, PseudoParams(0.8, 3, 20.0), negative=hand_on_object)
    assert (eroded[hand_on_object] == 0).all() and eroded[45, 45] == 1
    # with no confident pixel at all, the known negatives are still negatives
    diagonal = np.eye(5, 6, dtype=bool)
    flat = discrete_labels(np.full((5, 6), 0.3, np.float32), negative=diagonal)
    assert (flat[diagonal] == 0).all() and (flat[~diagonal] == 255).all()


def test_continuous_target_is_normalised_probability() -> None:
    t = continuous_target(_blob())
    assert t.max() == pytest.approx(1.0) and t.min() == pytest.approx(0.0)
    assert t[35, 50] == pytest.approx((0.6 - 0.2) / 0.7)


@settings(max_examples=40, deadline=None)
@given(arrays(np.float32, st.tuples(st.integers(1, 12), st.integers(1, 12)),
              elements=st.floats(0, 1, width=32)))
def test_normalise_range_and_order(p: np.ndarray) -> None:
    n = normalise(p)
    assert n.min() >= 0 and n.max() <= 1 + 1e-6
    flat_p, flat_n = p.ravel(), n.ravel()
    order = np.argsort(flat_p, kind="stable")
    assert np.all(np.diff(flat_n[order]) >= -1e-6)
    lab = discrete_labels(p)
    assert set(np.unique(lab)) <= {0, 1, 255}
    assert (lab == 1).sum() <= (n > 0.8).sum()


def test_skin_mask_finds_a_hand_coloured_blob_not_grey_or_blue() -> None:
    img = np.full((80, 80, 3), 128, np.uint8)
    img[10:40, 10:40] = (224, 172, 138)  # a typical skin tone
    img[50:70, 50:70] = (40, 60, 200)  # blue object
    m = skin_mask(img)
    assert m[20:30, 20:30].all()
    assert not m[55:65, 55:65].any() and not m[75, 5]
    tiny = np.full((80, 80, 3), 128, np.uint8)
    tiny[5, 5] = (224, 172, 138)  # a single skin-coloured pixel is noise
    assert not skin_mask(tiny).any()


def test_load_human_segmenter() -> None:
    assert load_human_segmenter("none") is no_human
    assert load_human_segmenter("baselines.motadapt.human:skin_mask") is skin_mask
    with pytest.raises(IvosError, match="cannot be loaded"):
        load_human_segmenter("baselines.motadapt.human:nope")
    with pytest.raises(IvosError, match="module:callable"):
        load_human_segmenter("skin")


def test_params_scale_with_the_frame_size() -> None:
    assert params_for("ivos-synth", 640) == IVOS and params_for("davis", 854) == DAVIS
    half = params_for("ivos-synth-small", 320)
    assert half.erosion == 1 and half.neg_distance == 10.0
    big = params_for("davis-2017", 1708)
    assert big.erosion == 29 and big.neg_distance == 440.0
