from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
import torch
from motadapt_fixtures import FakeIndex

from baselines.motadapt.train import TrainSettings, labels_from_mask, load_samples, train
from baselines.motadapt.weights import load_net, read_weights
from ivos_bench.errors import InputUnreadable, IvosError

FAST = TrainSettings(steps=6, seed=3, batch=2, lr=3e-3, max_side=64, crop=48,
                     checkpoint_every=3, threads=1)


def test_labels_from_mask() -> None:
    m = np.array([[0, 1, 2, 255]], np.uint8)
    assert labels_from_mask(m).tolist() == [[0, 1, 1, 255]]


def test_teacher_samples_carry_flow_of_the_moving_square() -> None:
    samples = load_samples(FakeIndex(1, 3), "teacher", FAST)
    assert len(samples) == 3 and all(s.flow is not None for s in samples)
    fl = samples[0].flow
    assert fl is not None
    assert np.median(fl[14:24, 10:20, 0]) > 1.5  # the square moves right
    last = samples[-1].flow
    assert last is not None
    assert np.median(last[14:24, 16:26, 0]) > 1.5  # last frame: reversed back-flow


@pytest.mark.parametrize("kind", ["student", "teacher"])
def test_train_writes_weights_deterministically_and_resumes(kind: str, tmp_path: Path) -> None:
    idx = FakeIndex(2, 3)
    a = tmp_path / "a.pt"
    losses = train(kind, idx, a, config="lite", settings=FAST, progress=False)
    assert len(losses) == 6 and all(np.isfinite(losses))
    net = load_net(a, kind)
    assert read_weights(a)["meta"]["steps"] == 6
    # same seed -> same bytes of the state
    b = tmp_path / "b.pt"
    train(kind, idx, b, config="lite", settings=FAST, progress=False)
    sa, sb = read_weights(a)["state_dict"], read_weights(b)["state_dict"]
    assert all(torch.equal(sa[k], sb[k]) for k in sa)
    # interrupted after 3 steps, then resumed: same result as uninterrupted
    c = tmp_path / "c.pt"
    half = TrainSettings(**{**FAST.__dict__, "steps": 3})
    train(kind, idx, c, config="lite", settings=half, progress=False)
    rest = train(kind, idx, c, config="lite", settings=FAST, resume=True, progress=False)
    assert len(rest) == 3
    sc = read_weights(c)["state_dict"]
    assert all(torch.equal(sa[k], sc[k]) for k in sa)
    assert net is not None


def test_training_reduces_loss(tmp_path: Path) -> None:
    s = TrainSettings(steps=30, seed=0, batch=2, lr=1e-2, max_side=64, crop=48,
                      checkpoint_every=100, threads=1)
    losses = train("student", FakeIndex(1, 2), tmp_path / "s.pt", settings=s, progress=False)
    assert np.mean(losses[-5:]) < 0.6 * np.mean(losses[:5])


@pytest.mark.parametrize("kind", ["student", "teacher"])
def test_the_paper_configuration_trains_and_loads(kind: str, tmp_path: Path) -> None:
    """issue 20: the `paper` networks (wide ResNet block counts) still train (on CPU here,
    CUDA where present) and their weights load as that configuration."""
    out = tmp_path / f"{kind}-paper.pt"
    settings = TrainSettings(steps=2, seed=0, batch=1, lr=1e-3, max_side=48, crop=32,
                             checkpoint_every=100, threads=1)
    losses = train(kind, FakeIndex(1, 2), out, config="paper", settings=settings,
                   progress=False)
    assert len(losses) == 2 and all(np.isfinite(losses))
    saved = read_weights(out)
    assert saved["net"]["name"] == "paper" and saved["net"]["width"] == 64
    net = load_net(out, kind)
    blocks = net.body if kind == "student" else net.fused  # type: ignore[union-attr]
    assert len(blocks) == (16 if kind == "student" else 5)


def test_resume_refuses_other_seed_and_bad_files(tmp_path: Path) -> None:
    out = tmp_path / "w.pt"
    train("student", FakeIndex(1, 2), out, settings=FAST, progress=False)
    other = TrainSettings(**{**FAST.__dict__, "seed": 9})
    with pytest.raises(IvosError, match="seed 3"):
        train("student", FakeIndex(1, 2), out, settings=other, resume=True, progress=False)
    with pytest.raises(IvosError, match="expected 'teacher'"):
        load_net(out, "teacher")
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not torch")
    with pytest.raises(InputUnreadable, match=r"bad\.pt"):
        load_net(bad, "student")
    with pytest.raises(IvosError, match="unknown network"):
        train("critic", FakeIndex(1, 2), out, settings=FAST, progress=False)


def test_weights_and_checkpoints_honour_the_umask(tmp_path: Path) -> None:
    old = os.umask(0o027)
    try:
        train("student", FakeIndex(1, 2), tmp_path / "out" / "w.pt", settings=FAST,
              progress=False)
    finally:
        os.umask(old)
    modes = {p.name: p.stat().st_mode & 0o777 for p in [tmp_path / "out",
                                                         *(tmp_path / "out").iterdir()]}
    assert modes == {"out": 0o750, "w.pt": 0o640, "w.pt.ckpt": 0o640}


def test_the_device_is_checked_before_training(tmp_path: Path) -> None:
    bad = TrainSettings(**{**FAST.__dict__, "device": "warp-drive"})
    with pytest.raises(IvosError, match="unknown device 'warp-drive'"):
        train("student", FakeIndex(1, 2), tmp_path / "s.pt", settings=bad, progress=False)
    if not torch.cuda.is_available():
        cuda = TrainSettings(**{**FAST.__dict__, "device": "cuda"})
        with pytest.raises(IvosError, match="CUDA is not available"):
            train("student", FakeIndex(1, 2), tmp_path / "s.pt", settings=cuda,
                  progress=False)
    assert not (tmp_path / "s.pt").exists()
