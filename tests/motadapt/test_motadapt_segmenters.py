from __future__ import annotations

from importlib.metadata import entry_points
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch
from motadapt_fixtures import TINY, clip, tiny_weights

from baselines.motadapt.adapt import adapt_student, pick_device, student_prob
from baselines.motadapt.nets import Student
from baselines.motadapt.segmenters import (
    Baseline,
    BaselineConfig,
    MotAdaptConfig,
    MotAdaptContinuous,
    MotAdaptDiscrete,
    TeacherConfig,
    TeacherSegmenter,
)
from ivos_bench.errors import IvosError
from ivos_bench.segmenter import Segmenter, TeachInfo

CPU = torch.device("cpu")


def test_adaptation_reduces_loss_and_moves_prediction_to_targets() -> None:
    torch.manual_seed(0)
    base = Student(TINY).eval()
    frames, masks = clip(2)
    targets = [m.astype(np.float32) for m in masks]
    valids = [np.ones(m.shape, bool) for m in masks]
    adapted, losses = adapt_student(base, frames, targets, valids, steps=15, lr=1e-2, seed=0,
                                    device=CPU)
    assert len(losses) == 15 and losses[-1] < 0.7 * losses[0]
    before = student_prob(base, frames[0], CPU)
    after = student_prob(adapted, frames[0], CPU)
    m = masks[0]
    assert after[m].mean() - after[~m].mean() > before[m].mean() - before[~m].mean() + 0.1
    # the base network is untouched
    assert np.array_equal(student_prob(base, frames[0], CPU), before)


def test_lr_1e5_barely_moves_the_network() -> None:
    # why the lite preset adapts with 1e-3 (docs/motadapt.md)
    torch.manual_seed(0)
    base = Student(TINY).eval()
    frames, masks = clip(2)
    t = [m.astype(np.float32) for m in masks]
    v = [np.ones(m.shape, bool) for m in masks]
    _, slow = adapt_student(base, frames, t, v, steps=15, lr=1e-5, seed=0, device=CPU)
    _, fast = adapt_student(base, frames, t, v, steps=15, lr=1e-3, seed=0, device=CPU)
    assert slow[-1] > 0.95 * slow[0]
    assert fast[-1] < slow[-1]


def _cfg(cls: type, w: dict[str, str], **kw: Any) -> Any:
    if cls is MotAdaptConfig:
        return MotAdaptConfig(weights=w["student"], teacher_weights=w["teacher"], device="cpu",
                              **kw)
    kind = "teacher" if cls is TeacherConfig else "student"
    return cls(weights=w[kind], device="cpu", **kw)


def test_motadapt_discrete_end_to_end(tmp_path: Path) -> None:
    w = tiny_weights(tmp_path)
    frames, _ = clip(4)
    info = TeachInfo(protocol="hri", sequence_id="teaching/x/x1/translation/indoor",
                     frame_indices=(0, 1), dataset="ivos-synth", seed=5)
    seg = MotAdaptDiscrete(_cfg(MotAdaptConfig, w, human_segmenter="none", lr=1e-2, steps=15))
    seg.teach(frames[:2], None, info)
    labels = seg.pseudo_labels()
    assert len(labels) == 2
    for lab in labels:
        assert lab.dtype == np.uint8 and lab.shape == frames[0].shape[:2]
        assert set(np.unique(lab)) <= {0, 1, 255} and (lab == 1).any()
    assert len(seg.losses) == 15 and seg.losses[-1] < seg.losses[0]
    out = seg.segment(frames[3])
    assert out.shape == (48, 64) and out.dtype == np.float32
    assert out.min() >= 0 and out.max() <= 1
    # adapted towards its pseudo-labels, away from the baseline's output
    base = Baseline(_cfg(BaselineConfig, w))
    p0, b0 = seg.segment(frames[0]), base.segment(frames[0])
    pos, neg = labels[0] == 1, labels[0] == 0
    assert p0[pos].mean() - p0[neg].mean() > b0[pos].mean() - b0[neg].mean()
    # deterministic: same config and seed, same output
    again = MotAdaptDiscrete(_cfg(MotAdaptConfig, w, human_segmenter="none", lr=1e-2, steps=15))
    again.teach(frames[:2], None, info)
    assert np.array_equal(again.segment(frames[3]), out)


def test_motadapt_continuous_and_pluggable_human_segmenter(tmp_path: Path) -> None:
    w = tiny_weights(tmp_path)
    frames, _ = clip(3)
    seg = MotAdaptContinuous(_cfg(MotAdaptConfig, w, human_segmenter="none"))
    seg.teach(frames[:2], None, TeachInfo(protocol="unsupervised", sequence_id="v"))
    assert all(set(np.unique(lab)) <= {0, 1} for lab in seg.pseudo_labels())
    # a human segmenter that claims every pixel leaves nothing to learn from
    all_human = MotAdaptDiscrete(_cfg(MotAdaptConfig, w,
                                      human_segmenter="motadapt_fixtures:everything_human"))
    all_human.teach(frames[:2], None, TeachInfo(protocol="hri", sequence_id="s"))
    assert all((lab == 255).all() for lab in all_human.pseudo_labels())
    base = Baseline(_cfg(BaselineConfig, w))
    assert np.allclose(all_human.segment(frames[2]), base.segment(frames[2]), atol=1e-6)
    # human_label=negative: the human's pixels are negatives instead
    known = MotAdaptDiscrete(_cfg(MotAdaptConfig, w, human_label="negative",
                                  human_segmenter="motadapt_fixtures:everything_human"))
    known.teach(frames[:2], None, TeachInfo(protocol="hri", sequence_id="s"))
    assert all((lab == 0).all() for lab in known.pseudo_labels())


def test_teacher_segments_video_with_motion(tmp_path: Path) -> None:
    w = tiny_weights(tmp_path)
    frames, _ = clip(3)
    seg = TeacherSegmenter(_cfg(TeacherConfig, w))
    assert seg.uses_video_context()
    outs = list(seg.segment_video(iter(frames)))
    assert len(outs) == 3 and all(o.shape == (48, 64) for o in outs)
    assert all(o.min() >= 0 and o.max() <= 1 for o in outs)
    assert len(list(seg.segment_video(iter(frames[:1])))) == 1
    # frame-by-frame use keeps the previous frame for motion; a new sequence resets it
    seg.begin_sequence("s", [0, 1])
    first = seg.segment(frames[0])
    seg.begin_sequence("s", [0, 1])
    assert np.array_equal(seg.segment(frames[0]), first)


def test_max_side_processes_smaller_and_returns_full_size(tmp_path: Path) -> None:
    w = tiny_weights(tmp_path)
    frames, _ = clip(2)
    seg = Baseline(_cfg(BaselineConfig, w, max_side=32))
    assert seg.segment(frames[0]).shape == (48, 64)


def test_errors_name_the_file(tmp_path: Path) -> None:
    with pytest.raises(IvosError, match=r"missing\.pt"):
        Baseline(BaselineConfig(weights=str(tmp_path / "missing.pt"), device="cpu"))
    with pytest.raises(IvosError, match="paper"):
        Baseline(BaselineConfig(config="paper", device="cpu"))
    with pytest.raises(IvosError, match="module:callable"):
        MotAdaptDiscrete(MotAdaptConfig(human_segmenter="skin", device="cpu"))
    w = tiny_weights(tmp_path)
    with pytest.raises(ValueError, match="uint8"):
        Baseline(_cfg(BaselineConfig, w)).segment(np.zeros((4, 4), np.float32))


def test_registered_entry_points() -> None:
    eps = {ep.name: ep for ep in entry_points(group="ivos_bench.segmenters")}
    for name in ("baseline", "teacher", "motadapt-continuous", "motadapt-discrete"):
        cls = eps[name].load()
        assert issubclass(cls, Segmenter) and cls.name == name
        assert set(cls.protocols) == {"hri", "unsupervised"}
    assert pick_device("auto").type in ("cpu", "cuda")


def test_augmented_adaptation_is_seeded_and_keeps_targets_aligned() -> None:
    from baselines.motadapt.adapt import Augment, _warp

    frames, masks = clip(2)
    img = frames[0].copy()
    img[..., 0] = masks[0] * 255  # the target drawn into the image itself
    rng = np.random.default_rng(0)
    for _ in range(5):
        ones = np.ones((48, 64), bool)
        wi, wt, wv = _warp(rng, Augment(), img, masks[0].astype(np.float32), ones)
        agree = ((wi[..., 0] > 127) == (wt > 0.5))[wv]
        assert agree.mean() > 0.95
    torch.manual_seed(0)
    base = Student(TINY).eval()
    t = [m.astype(np.float32) for m in masks]
    v = [np.ones(m.shape, bool) for m in masks]
    a1, l1 = adapt_student(base, frames, t, v, steps=10, lr=1e-2, seed=4, device=CPU,
                           augment=Augment())
    a2, l2 = adapt_student(base, frames, t, v, steps=10, lr=1e-2, seed=4, device=CPU,
                           augment=Augment())
    assert l1 == l2 and np.array_equal(student_prob(a1, frames[1], CPU),
                                       student_prob(a2, frames[1], CPU))
    _, l3 = adapt_student(base, frames, t, v, steps=10, lr=1e-2, seed=5, device=CPU,
                          augment=Augment())
    assert l3 != l1
    # several augmented copies per step: one batch, still seeded
    _, l4 = adapt_student(base, frames, t, v, steps=3, lr=1e-2, seed=4, device=CPU,
                          augment=Augment(copies=3), balanced=True, head_lr_mult=5)
    _, l5 = adapt_student(base, frames, t, v, steps=3, lr=1e-2, seed=4, device=CPU,
                          augment=Augment(copies=3), balanced=True, head_lr_mult=5)
    assert len(l4) == 3 and l4 == l5


def test_bundled_lite_weights_load_and_segment() -> None:
    from importlib.resources import as_file

    from baselines.motadapt.weights import bundled_weights, read_weights

    for kind in ("student", "teacher"):
        with as_file(bundled_weights(kind, "lite")) as path:
            meta = read_weights(path)["meta"]
        assert meta["seed"] == 0 and meta["threads"] == 1
    frames, _ = clip(2)
    out = Baseline(BaselineConfig(device="cpu")).segment(frames[0])
    assert out.shape == (48, 64) and np.isfinite(out).all()


def test_preset_adaptation_defaults(tmp_path: Path) -> None:
    """lite: 50 steps, lr 1e-3, head x20, balanced loss; paper: the paper's 15 / 1e-5 plain;
    both adapt at full size (live: 0.75, tests/live)."""
    w = tiny_weights(tmp_path)

    def settings(seg: MotAdaptDiscrete) -> tuple[Any, ...]:
        return (seg._steps(), seg._lr(), seg._head_lr_mult(), seg._balanced(),
                seg.config.adapt_scale)

    assert settings(MotAdaptDiscrete(_cfg(MotAdaptConfig, w))) == (50, 1e-3, 20.0, True, 1.0)
    paper = MotAdaptDiscrete(_cfg(MotAdaptConfig, w, config="paper"))
    assert settings(paper) == (15, 1e-5, 1.0, False, 1.0)
    mine = MotAdaptDiscrete(_cfg(MotAdaptConfig, w, steps=7, lr=0.1, head_lr_mult=2,
                                 loss="bootstrapped", adapt_scale=0.5))
    assert settings(mine) == (7, 0.1, 2.0, False, 0.5)
    with pytest.raises(IvosError, match="adapt_scale"):
        MotAdaptDiscrete(_cfg(MotAdaptConfig, w, adapt_scale=-1))


def test_min_side_enlarges_small_frames_to_the_training_side(tmp_path: Path) -> None:
    from baselines.motadapt.adapt import resize_frame

    img = np.zeros((30, 40, 3), np.uint8)
    assert resize_frame(img, 0, 80).shape == (60, 80, 3)
    assert resize_frame(img, 0, 0).shape == (30, 40, 3)
    assert resize_frame(img, 0, 20).shape == (30, 40, 3)
    assert resize_frame(img, 20, 80).shape == (15, 20, 3)
    w = tiny_weights(tmp_path)
    frames, _ = clip(1)
    seg = Baseline(_cfg(BaselineConfig, w, min_side=128))
    assert seg._min_side == 128
    out = seg.segment(frames[0])
    assert out.shape == (48, 64) and out.dtype == np.float32
    # -1: the long side the weights were trained at (the bundled lite ones: 320)
    assert Baseline(BaselineConfig(device="cpu"))._min_side == 320
    assert Baseline(_cfg(BaselineConfig, w))._min_side == 0  # no max_side in their meta


def test_freeze_keeps_the_leading_stages_and_trains_the_rest() -> None:
    torch.manual_seed(0)
    base = Student(TINY).eval()
    frames, masks = clip(2)
    t = [m.astype(np.float32) for m in masks]
    v = [np.ones(m.shape, bool) for m in masks]
    before = {n: p.detach().clone() for n, p in base.named_parameters()}
    adapted, _ = adapt_student(base, frames, t, v, steps=5, lr=1e-2, seed=0, device=CPU,
                               freeze=2)  # the stem and the first block
    kept = {n for n, p in adapted.named_parameters() if torch.equal(p, before[n])}
    frozen = {n for n, _ in base.named_parameters() if n.startswith(("stem.", "body.0."))}
    assert kept == frozen
    assert all(p.requires_grad for p in adapted.parameters())  # restored for later training
    full, _ = adapt_student(base, frames, t, v, steps=5, lr=1e-2, seed=0, device=CPU)
    assert not any(torch.equal(p, before[n]) for n, p in full.named_parameters())
    with pytest.raises(ValueError, match="freeze must be 0"):
        adapt_student(base, frames, t, v, steps=1, lr=1e-2, seed=0, device=CPU,
                      freeze=len(base.body) + 2)


def test_bad_freeze_is_a_clean_error(tmp_path: Path) -> None:
    w = tiny_weights(tmp_path)
    with pytest.raises(IvosError, match="--param freeze"):
        MotAdaptDiscrete(MotAdaptConfig(weights=w["student"], teacher_weights=w["teacher"],
                                        freeze=99))


def test_loading_motadapt_pays_the_optimiser_import_not_the_first_teach() -> None:
    # torch imports torch._dynamo when the first optimiser is made (about 1 s); a live
    # session would wait for it inside teach(), so loading the segmenter does it
    import subprocess
    import sys

    code = ("import sys; from baselines.motadapt.segmenters import MotAdaptDiscrete; "
            "assert 'torch._dynamo' not in sys.modules; MotAdaptDiscrete(); "
            "assert 'torch._dynamo' in sys.modules")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=Path(__file__).resolve().parents[2], check=False)
    assert done.returncode == 0, done.stderr


def test_adapt_scale_adapts_on_the_frames_shrunk_by_area() -> None:
    import cv2

    torch.manual_seed(0)
    base = Student(TINY).eval()
    frames, masks = clip(2)
    t = [m.astype(np.float32) for m in masks]
    v = [np.ones(m.shape, bool) for m in masks]
    h, w = frames[0].shape[:2]
    size = (w // 2, h // 2)
    small = [cv2.resize(f, size, interpolation=cv2.INTER_AREA) for f in frames]
    small_t = [cv2.resize(x, size, interpolation=cv2.INTER_NEAREST) for x in t]
    small_v = [cv2.resize(x.astype(np.uint8), size, interpolation=cv2.INTER_NEAREST) > 0
               for x in v]
    kw: dict[str, Any] = {"steps": 3, "lr": 1e-2, "seed": 0, "device": CPU}
    halved, _ = adapt_student(base, frames, t, v, adapt_scale=0.5, **kw)
    shrunk, _ = adapt_student(base, small, small_t, small_v, **kw)
    full, _ = adapt_student(base, frames, t, v, **kw)
    same = [torch.equal(a, b) for a, b in zip(halved.state_dict().values(),
                                               shrunk.state_dict().values(), strict=True)]
    assert all(same)
    assert not all(torch.equal(a, b) for a, b in zip(halved.state_dict().values(),
                                                      full.state_dict().values(), strict=True))
    assert student_prob(halved, frames[0], CPU).shape == (h, w)  # segments at full size
