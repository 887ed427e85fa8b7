"""``index`` with the dataset and the index in S3 (a moto server): the same tables, bytes
and fingerprint as from the local disk, for every layout; options and credentials from
the standard places and ``--storage-option``, never written or printed; clean errors."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from cli_main import run_main
from s3_server import S3Server

from ivos_bench import open_index
from ivos_bench.index.build import build_index
from ivos_bench.index.schema import TABLES
from ivos_bench.layouts.validate import validate_path
from ivos_bench.synth import generate

LAYOUTS = ("raw", "release", "davis", "fbms")


@pytest.fixture(scope="module")
def worlds(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Path, Path]]:
    """layout -> (tiny world folder, its index built from the local disk)."""
    base = tmp_path_factory.mktemp("worlds")
    out = {}
    for layout in LAYOUTS:
        generate(base / layout, "tiny", 0, layout, progress=False)
        build_index(base / layout, base / f"{layout}.index")
        out[layout] = (base / layout, base / f"{layout}.index")
    return out


@pytest.mark.parametrize("layout", LAYOUTS)
def test_index_from_s3_equals_local(s3: S3Server, s3_bucket: str, worlds: dict,
                                    layout: str, capsys: pytest.CaptureFixture[str]) -> None:
    folder, local_index = worlds[layout]
    s3.upload(folder, f"{s3_bucket}/world")
    code, _, err = run_main(["index", f"{s3_bucket}/world", "-o", f"{s3_bucket}/world.index"],
                              capsys)
    assert code == 0, err
    fs = s3.filesystem()
    base = s3_bucket.removeprefix("s3://")
    for name in TABLES:
        assert fs.cat(f"{base}/world.index/{name}.parquet") == \
            (local_index / f"{name}.parquet").read_bytes(), name
    remote, local = open_index(f"{s3_bucket}/world.index"), open_index(local_index)
    assert remote.info.fingerprint == local.info.fingerprint
    assert remote.info.root == f"{s3_bucket}/world"
    seq = local.sequence_ids()[0]
    annotated = local.frames(sequence=seq).query("annotated")["frame_index"].tolist()
    assert np.array_equal(remote.image(seq, 0), local.image(seq, 0))
    assert np.array_equal(remote.mask(seq, annotated[0]), local.mask(seq, annotated[0]))


def test_validate_in_s3_finds_what_local_finds(s3: S3Server, s3_bucket: str,
                                               worlds: dict) -> None:
    folder, _ = worlds["raw"]
    broken = folder.parent / "raw-broken"
    if not broken.exists():
        import shutil

        shutil.copytree(folder, broken)
        ann = next(broken.glob("teaching/*/*/*/*/annotations.json"))
        ann.write_text(ann.read_text().replace('"all_points_x":[', '"all_points_x":[1e9,', 1))
    s3.upload(broken, f"{s3_bucket}/broken")

    def key(p: object, root: str) -> tuple:
        d = dict(vars(p))
        d["file"] = str(d["file"]).removeprefix(root).lstrip("/")
        return tuple(sorted(d.items()))

    local = sorted(key(p, str(broken)) for p in validate_path(broken))
    remote = sorted(key(p, f"{s3_bucket}/broken") for p in validate_path(f"{s3_bucket}/broken"))
    assert remote == local
    assert any(dict(p)["severity"] == "error" for p in local)


def _clean_env(s3: S3Server) -> dict[str, str]:
    """The environment without the server's: a command must get it from its options."""
    return {k: v for k, v in os.environ.items() if not k.startswith("AWS_")}


def test_storage_options_reach_the_store_and_never_the_outputs(s3: S3Server, s3_bucket: str,
                                                               worlds: dict) -> None:
    folder, _ = worlds["davis"]
    s3.upload(folder, f"{s3_bucket}/world")
    secret = "s3cr3t-" + "x" * 12
    fs = s3.filesystem()
    # the server accepts any key pair: this one is set in the bucket-less env only via options
    cmd = [sys.executable, "-m", "ivos_bench", "index", f"{s3_bucket}/world",
           "-o", f"{s3_bucket}/world.index", "--storage-option", f"endpoint_url={s3.endpoint}",
           "--storage-option", "key=someone", "--storage-option", f"secret={secret}"]
    env = _clean_env(s3) | {"AWS_DEFAULT_REGION": "us-east-1"}
    done = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode == 0, done.stderr
    assert secret not in done.stdout + done.stderr
    base = s3_bucket.removeprefix("s3://")
    for key in fs.find(f"{base}/world.index"):
        assert secret.encode() not in fs.cat(key), key
    # without the endpoint the command cannot reach the server: a clear one-line error
    bad = subprocess.run(cmd[:7], capture_output=True, text=True, env=env | {
        "AWS_ENDPOINT_URL": "http://127.0.0.1:9"}, timeout=120)
    assert bad.returncode != 0
    assert "Traceback" not in bad.stderr
    assert f"{s3_bucket}/world" in bad.stderr


def test_missing_dataset_and_existing_index(s3: S3Server, s3_bucket: str, worlds: dict,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run_main(["index", f"{s3_bucket}/nothing", "-o", f"{s3_bucket}/i"], capsys)
    assert code != 0
    assert f"{s3_bucket}/nothing: no such folder" in err and "Traceback" not in err
    folder, _ = worlds["davis"]
    s3.upload(folder, f"{s3_bucket}/world")
    argv = ["index", f"{s3_bucket}/world", "-o", f"{s3_bucket}/world.index"]
    assert run_main(argv, capsys)[0] == 0
    code, _, err = run_main(argv, capsys)
    assert code != 0 and "exists and is not empty (use --force" in err
    fs = s3.filesystem()
    base = s3_bucket.removeprefix("s3://")
    fs.pipe_file(f"{base}/world.index/stale.parquet", b"old")
    assert run_main([*argv, "--force"], capsys)[0] == 0
    assert not fs.exists(f"{base}/world.index/stale.parquet")  # replaced as a whole
    assert open_index(f"{s3_bucket}/world.index").info.counts["sequences"] > 0


def test_a_mixed_index_is_refused(s3: S3Server, s3_bucket: str, worlds: dict) -> None:
    """A store has no folder rename: a table of another build (an interrupted --force, a
    copy by hand) is caught by the provenance keys of its footer."""
    from ivos_bench.errors import IvosError

    fs = s3.filesystem()
    base = s3_bucket.removeprefix("s3://")
    folder, _ = worlds["davis"]
    s3.upload(folder, f"{s3_bucket}/world")
    build_index(f"{s3_bucket}/world", f"{s3_bucket}/a.index")
    other, _ = worlds["fbms"]
    s3.upload(other, f"{s3_bucket}/other")
    build_index(f"{s3_bucket}/other", f"{s3_bucket}/b.index")
    fs.pipe_file(f"{base}/a.index/frames.parquet", fs.cat(f"{base}/b.index/frames.parquet"))
    with pytest.raises(IvosError, match=r"frames\.parquet"):
        open_index(f"{s3_bucket}/a.index")


def test_storage_cache_keeps_each_file_read(s3: S3Server, s3_bucket: str, worlds: dict,
                                            tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    folder, local_index = worlds["davis"]
    s3.upload(folder, f"{s3_bucket}/world")
    cache = tmp_path / "cache"
    code, _, err = run_main(["index", f"{s3_bucket}/world", "-o", str(tmp_path / "idx"),
                             "--storage-cache", str(cache)], capsys)
    assert code == 0, err
    assert (tmp_path / "idx/frames.parquet").read_bytes() == \
        (local_index / "frames.parquet").read_bytes()
    assert len([p for p in cache.rglob("*") if p.is_file()]) > 0


def test_an_unreachable_store_is_not_a_missing_index(s3: S3Server, s3_bucket: str) -> None:
    """fsspec answers "does it exist?" with False for a store it cannot reach; the user
    must read that the store failed, not that the index is missing."""
    env = _clean_env(s3) | {"AWS_ENDPOINT_URL": "http://127.0.0.1:9",
                            "AWS_ACCESS_KEY_ID": "k", "AWS_SECRET_ACCESS_KEY": "s",
                            "AWS_DEFAULT_REGION": "us-east-1", "AWS_MAX_ATTEMPTS": "1"}
    done = subprocess.run([sys.executable, "-m", "ivos_bench", "info", f"{s3_bucket}/x.index"],
                          capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode != 0
    assert "store request failed" in done.stderr and f"{s3_bucket}/x.index" in done.stderr
    assert "no meta/info.json" not in done.stderr and "Traceback" not in done.stderr
