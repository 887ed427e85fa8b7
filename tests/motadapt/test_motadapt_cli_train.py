from __future__ import annotations

from pathlib import Path

import numpy as np
from click.testing import CliRunner
from motadapt_fixtures import clip
from PIL import Image

from baselines.motadapt.weights import load_net, read_weights
from ivos_bench.cli import cli


def _davis(root: Path) -> Path:
    """A two-sequence DAVIS-layout dataset (palette PNG annotations)."""
    for s in range(2):
        frames, masks = clip(3, seed=s)
        name = f"seq{s}"
        (root / "JPEGImages/480p" / name).mkdir(parents=True)
        (root / "Annotations/480p" / name).mkdir(parents=True)
        for i, (f, m) in enumerate(zip(frames, masks, strict=True)):
            Image.fromarray(f).save(root / "JPEGImages/480p" / name / f"{i:05d}.jpg", quality=95)
            p = Image.fromarray(m.astype(np.uint8), mode="P")
            p.putpalette([0, 0, 0, 128, 0, 0] + [0] * 762)
            p.save(root / "Annotations/480p" / name / f"{i:05d}.png")
    (root / "ImageSets/2016").mkdir(parents=True)
    (root / "ImageSets/2016/train.txt").write_text("seq0\nseq1\n")
    (root / "ImageSets/2016/val.txt").write_text("")
    return root


def test_train_verb_writes_loadable_weights_and_resumes(tmp_path: Path) -> None:
    from ivos_bench.index.build import build_index

    data = _davis(tmp_path / "davis")
    build_index(data, tmp_path / "idx", progress=False)
    out = tmp_path / "w" / "student.pt"
    runner = CliRunner()
    args = ["train", "student", "--data", str(tmp_path / "idx"), "-o", str(out), "--steps", "3",
            "--batch", "2", "--max-side", "64", "--crop", "48", "--threads", "1", "--seed", "1"]
    res = runner.invoke(cli, args)
    assert res.exit_code == 0, res.output
    assert "wrote" in res.output and out.is_file() and out.with_name("student.pt.ckpt").is_file()
    load_net(out, "student")
    meta = read_weights(out)["meta"]
    assert meta["steps"] == 3 and meta["seed"] == 1 and meta["data_fingerprint"]
    res = runner.invoke(cli, [*args[:-4], "--steps", "5", "--seed", "1", "--resume"])
    assert res.exit_code == 0, res.output
    assert read_weights(out)["meta"]["steps"] == 5
    res = runner.invoke(cli, ["train", "critic", "--data", str(tmp_path / "idx"), "-o", str(out)])
    assert res.exit_code != 0 and "critic" in res.output
