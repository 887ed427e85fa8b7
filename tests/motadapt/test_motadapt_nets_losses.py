from __future__ import annotations

import math

import pytest
import torch
import torch.nn.functional as F
from hypothesis import given, settings
from hypothesis import strategies as st

from baselines.motadapt.losses import balanced_bootstrapped_bce, bootstrapped_bce, bootstrapped_ce
from baselines.motadapt.nets import PRESETS, NetConfig, Student, Teacher, build, preset


@pytest.mark.parametrize("name", ["lite", "paper"])
def test_networks_output_logits_at_input_size(name: str) -> None:
    cfg = preset(name)
    torch.manual_seed(0)
    x = torch.rand(2, 3, 37, 53) * 255
    s = Student(cfg).eval()
    t = Teacher(cfg).eval()
    with torch.no_grad():
        assert s(x).shape == (2, 37, 53)
        assert t(x, x).shape == (2, 37, 53)


def test_paper_block_counts() -> None:
    cfg = PRESETS["paper"]
    assert len(Student(cfg).body) == 16
    t = Teacher(cfg)
    assert (len(t.app), len(t.mot), len(t.fused)) == (11, 11, 5)


def test_teacher_fuses_by_product_of_relu_streams() -> None:
    torch.manual_seed(0)
    t = Teacher(NetConfig(width=8, stream_blocks=1, fused_blocks=1)).eval()
    x = torch.rand(1, 3, 16, 16) * 255
    flow = torch.rand(1, 3, 16, 16) * 255
    with torch.no_grad():
        a = F.relu(t.app(t.app_stem((x - torch.tensor([123.7, 116.3, 103.5]).view(1, 3, 1, 1))
                                    / torch.tensor([58.4, 57.1, 57.4]).view(1, 3, 1, 1))))
        fused = t.fuse(x, flow)
        assert fused.shape == a.shape
        # zeroing the motion stream's features kills the fused map: it is a product
        for p in t.mot_stem.parameters():
            p.zero_()
        assert torch.count_nonzero(t.fuse(x, flow)) == 0
        assert torch.count_nonzero(a) > 0


def test_build_rejects_unknown() -> None:
    with pytest.raises(ValueError):
        build("critic", PRESETS["lite"])
    with pytest.raises(ValueError):
        preset("huge")
    assert NetConfig.from_dict(PRESETS["paper"].to_dict()) == PRESETS["paper"]


def test_bootstrapped_ce_hand_made() -> None:
    # one image, 8 pixels, logits 0 everywhere except two confident wrong pixels
    logits = torch.zeros(1, 2, 4)
    labels = torch.tensor([[[1, 1, 0, 0], [1, 0, 255, 255]]], dtype=torch.uint8)
    logits[0, 0, 0] = -3.0  # label 1, predicted background: loss log(1+e^3)
    logits[0, 0, 2] = 3.0  # label 0, predicted foreground: loss log(1+e^3)
    # 6 valid pixels -> k = ceil(1.5) = 2 hardest: the two wrong ones
    expected = math.log1p(math.exp(3.0))
    assert bootstrapped_ce(logits, labels).item() == pytest.approx(expected, rel=1e-5)
    # fraction 1: plain mean over the 6 valid pixels (4 at log 2)
    plain = (2 * expected + 4 * math.log(2)) / 6
    assert bootstrapped_ce(logits, labels, fraction=1.0).item() == pytest.approx(plain, rel=1e-5)


def test_ignored_pixels_contribute_nothing() -> None:
    logits = torch.zeros(1, 2, 2)
    labels = torch.tensor([[[1, 255], [255, 255]]], dtype=torch.uint8)
    base = bootstrapped_ce(logits, labels).item()
    logits2 = logits.clone()
    logits2[0, 1, 1] = -50.0  # ignored pixel: any value
    assert bootstrapped_ce(logits2, labels).item() == pytest.approx(base)
    lg = logits2.clone().requires_grad_(True)
    bootstrapped_ce(lg, labels).backward()
    assert lg.grad is not None and lg.grad[0, 1, 1] == 0 and lg.grad[0, 0, 0] != 0
    empty = torch.full((1, 2, 2), 255, dtype=torch.uint8)
    z = bootstrapped_ce(lg, empty)
    assert z.item() == 0.0 and z.requires_grad


def test_per_image_mean_over_images() -> None:
    logits = torch.zeros(2, 1, 4)
    labels = torch.tensor([[[1, 1, 1, 1]], [[255, 255, 255, 255]]], dtype=torch.uint8)
    assert bootstrapped_ce(logits, labels).item() == pytest.approx(math.log(2))


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-8, 8), min_size=4, max_size=40), st.floats(0.05, 1.0))
def test_bootstrap_is_mean_of_top_fraction(values: list[float], frac: float) -> None:
    logits = torch.tensor(values, dtype=torch.float64).view(1, 1, -1)
    target = torch.full_like(logits, 0.3)
    pix = F.binary_cross_entropy_with_logits(logits, target, reduction="none").flatten()
    k = max(1, math.ceil(frac * pix.numel()))
    expected = torch.sort(pix, descending=True).values[:k].mean().item()
    got = bootstrapped_bce(logits, target, fraction=frac).item()
    assert got == pytest.approx(expected, rel=1e-9, abs=1e-12)
    assert got >= pix.mean().item() - 1e-12


def test_balanced_bootstrapped_bce_weights_the_classes_equally() -> None:
    logits = torch.zeros(1, 1, 10)
    target = torch.zeros(1, 1, 10)
    target[0, 0, 0] = 1.0  # one positive against nine negatives, all at loss log 2
    valid = torch.ones(1, 1, 10, dtype=torch.bool)
    valid[0, 0, 9] = False
    logits[0, 0, 1] = 3.0  # one hard negative
    hard = float(torch.nn.functional.softplus(torch.tensor(3.0)))
    log2 = math.log(2.0)
    # positives: the one pixel; negatives (8 valid): the hardest ceil(0.25 * 8) = 2
    expected = 0.5 * log2 + 0.5 * (hard + log2) / 2
    got = balanced_bootstrapped_bce(logits, target, valid).item()
    assert got == pytest.approx(expected, rel=1e-5)
    assert balanced_bootstrapped_bce(logits, target, torch.zeros_like(valid)).item() == 0.0
