"""Size and speed of the rerun recordings ``ivos-bench view`` writes (issue 9).

Builds a 480x640 teaching sequence in the IVOS raw layout (camera-like JPEG frames, one
VIA 2 polygon per frame), indexes it, writes a RUN_DIR with a prediction and a
probability per frame plus scores, then times ``write_recording`` for three contents:
frames only is not separable through the public call, so it measures (a) ground truth +
polygons, (b) + the run. Speed is frames/s and, because the machine is shared, a ratio
against a reference in the same process: decoding every frame's JPEG once with OpenCV.

Run: ``.venv/bin/python benchmarks/bench_viz.py [--frames 150] [--out DIR]``
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
from PIL import Image

from ivos_bench.run_folder import RUN_SCHEMA, RUN_SCHEMA_VERSION

H, W = 480, 640


def _camera_frame(rng: np.random.Generator, base: np.ndarray, i: int, noise: float
                  ) -> tuple[np.ndarray, np.ndarray]:
    """A smooth scene panning slowly + sensor noise (std ``noise`` grey levels), and a moving
    ellipse (the object). The noise sets the JPEG size, and so most of the .rrd size."""
    img = np.roll(base, 2 * i, axis=1).astype(np.int16)
    cx, cy = 200 + 2 * i, 240 + int(30 * np.sin(i / 15))
    poly = cv2.ellipse2Poly((cx, cy), (70, 110), (i * 2) % 360, 0, 360, 12)
    cv2.fillPoly(img, [poly], (40, 90, 200))
    img += rng.normal(0, noise, img.shape).astype(np.int16)
    return np.clip(img, 0, 255).astype(np.uint8), poly.astype(np.float64)


def make_dataset(root: Path, n: int, noise: float, seed: int = 0) -> None:
    rng = np.random.default_rng(seed)
    seq = root / "teaching/bottle/bottle2/scale/indoor"
    (seq / "frames").mkdir(parents=True)
    (root / "dataset.json").write_text(json.dumps({"layout": "ivos-raw", "layout_version": 1,
                                                   "name": "bench-viz", "fps": 30.0}))
    (seq / "session.json").write_text(json.dumps({
        "kind": "teaching", "category": "bottle", "instance": "bottle2",
        "transformation": "scale", "illumination": "indoor", "fps": 30.0, "width": W,
        "height": H, "num_frames": n}))
    low = rng.integers(0, 255, (H // 16, W // 16, 3), dtype=np.uint8)
    base = cv2.GaussianBlur(cv2.resize(low, (W, H), interpolation=cv2.INTER_CUBIC), (9, 9), 0)
    via: dict[str, dict] = {}
    for i in range(n):
        img, poly = _camera_frame(rng, base, i, noise)
        name = f"{i:06d}.jpg"
        cv2.imwrite(str(seq / "frames" / name), img, [cv2.IMWRITE_JPEG_QUALITY, 90])
        via[f"{name}-1"] = {"filename": name, "size": -1, "file_attributes": {}, "regions": [{
            "shape_attributes": {"name": "polygon", "all_points_x": poly[:, 0].tolist(),
                                 "all_points_y": poly[:, 1].tolist()},
            "region_attributes": {"category": "bottle", "instance": "bottle2",
                                  "role": "object"}}]}
    (seq / "annotations.json").write_text(json.dumps(via))


def make_run(idx: object, run: Path, seq: str) -> None:
    run.mkdir()
    (run / "run.json").write_text(json.dumps({"schema": RUN_SCHEMA,
                                             "schema_version": RUN_SCHEMA_VERSION, "units": []}))
    frames = idx.frames(sequence=seq)  # type: ignore[attr-defined]
    rows = []
    for fi, name in zip(frames["frame_index"], frames["name"], strict=True):
        gt = idx.mask(seq, int(fi))  # type: ignore[attr-defined]
        pred = np.roll(gt, 5, axis=1)
        p = run / "predictions" / seq / f"{name}.png"
        p.parent.mkdir(parents=True, exist_ok=True)
        Image.fromarray(pred, mode="L").save(p)
        prob = cv2.GaussianBlur(pred.astype(np.float32) * 255, (31, 31), 0).astype(np.uint8)
        q = run / "probabilities" / seq / "1" / f"{name}.png"
        q.parent.mkdir(parents=True, exist_ok=True)
        Image.fromarray(prob, mode="L").save(q)
        rows.append(dict(sequence_id=seq, split="scale", frame_index=int(fi), name=name,
                         object_id=1, instance="bottle2", J=0.8, F=0.7, F_precision=0.7,
                         F_recall=0.7))
    pd.DataFrame(rows).to_parquet(run / "scores.parquet")


def _best_of(k: int, fn) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    """(best wall seconds, best CPU seconds of this process, rerun's threads included)."""
    wall = cpu = float("inf")
    for _ in range(k):
        t, c = time.perf_counter(), time.process_time()
        fn()
        wall = min(wall, time.perf_counter() - t)
        cpu = min(cpu, time.process_time() - c)
    return wall, cpu


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=150)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--noise", type=float, default=2.0, help="sensor noise std, grey levels")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()

    from ivos_bench import open_index
    from ivos_bench.index.build import build_index
    from ivos_bench.viz import write_recording

    with tempfile.TemporaryDirectory() as tmp:
        d = Path(args.out or tmp)
        make_dataset(d / "ds", args.frames, args.noise)
        build_index(d / "ds", d / "idx", progress=False)
        idx = open_index(d / "idx")
        seq = "teaching/bottle/bottle2/scale/indoor"
        make_run(idx, d / "run", seq)
        files = sorted((d / "ds" / seq / "frames").glob("*.jpg"))
        jpeg_bytes = sum(f.stat().st_size for f in files)
        raw = args.frames * H * W * 3

        def decode() -> None:
            for f in files:
                cv2.imdecode(np.frombuffer(f.read_bytes(), np.uint8), cv2.IMREAD_COLOR)

        t_ref, c_ref = _best_of(args.repeat, decode)
        results = []
        for label, runs in (("frames + ground truth + polygons", []),
                            ("... + run (prediction, probability, scores)", [d / "run"])):
            out = d / f"v{len(results)}.rrd"
            # a fresh index each time: its table cache must not favour later repeats
            t, c = _best_of(args.repeat, lambda out=out, runs=runs: write_recording(
                open_index(d / "idx"), out, {"sequence": seq}, runs))
            size = out.stat().st_size
            results.append((label, t, c, size))
        n = args.frames
        print(f"sensor noise {args.noise}; {n} frames {W}x{H}; JPEG frames "
              f"{jpeg_bytes / n / 1e3:.1f} kB/frame; raw RGB {raw / 1e6:.1f} MB")
        print(f"reference: OpenCV JPEG decode of all frames {t_ref * 1e3:.0f} ms wall, "
              f"{c_ref / n * 1e3:.2f} ms CPU/frame")
        print("| contents | frames/s (wall) | CPU ms/frame | x decode (CPU) | .rrd size "
              "| / raw RGB | (.rrd - JPEG) / raw RGB |")
        print("|---|---|---|---|---|---|---|")
        for label, t, c, size in results:
            print(f"| {label} | {n / t:.0f} | {c / n * 1e3:.2f} | {c / c_ref:.1f} "
                  f"| {size / 1e6:.2f} MB | {size / raw:.3f} | {(size - jpeg_bytes) / raw:.3f} |")
        batched_vs_per_frame(files, args.repeat)


def batched_vs_per_frame(files: list[Path], repeat: int) -> None:
    """The same JPEG frames and 480x640 uint16 class maps, logged with ``send_columns``
    (what viz does) and with one ``rr.log`` per frame (the reference)."""
    import rerun as rr

    from ivos_bench.viz.log import SequenceTimeline, log_images, log_segmentations

    jpegs = [f.read_bytes() for f in files]
    maps = [np.full((H, W), 1302, np.uint16) for _ in files]
    tl = SequenceTimeline.from_fps(len(files), 30.0)

    out = Path(tempfile.mkdtemp()) / "ab.rrd"

    def rec() -> rr.RecordingStream:
        r = rr.RecordingStream("bench", recording_id="bench", send_properties=False)
        r.save(out)
        return r

    def batched() -> None:
        r = rec()
        log_images(r, "/s/image", tl, tl.frame_indices, jpegs)
        log_segmentations(r, "/s/gt", tl, tl.frame_indices, maps)
        r.flush()
        r.disconnect()

    def per_frame() -> None:
        r = rec()
        for i, (j, m) in enumerate(zip(jpegs, maps, strict=True)):
            r.set_time("frame", sequence=i)
            r.set_time("time", duration=float(tl.times_s[i]))
            r.log("/s/image", rr.EncodedImage(contents=j, media_type="image/jpeg"))
            r.log("/s/gt", rr.SegmentationImage(m))
        r.flush()
        r.disconnect()

    res: dict[str, list[tuple[float, float]]] = {"batched": [], "per_frame": []}
    for _ in range(repeat):  # alternate, so that load changes hit both alike
        res["batched"].append(_best_of(1, batched))
        res["per_frame"].append(_best_of(1, per_frame))
    (tb, cb), (tp, cp) = ((min(w for w, _ in v), min(c for _, c in v)) for v in res.values())
    n = len(files)
    print(f"\nlogging only (to a file), JPEG + uint16 class map per frame: send_columns "
          f"{n / tb:.0f} frames/s ({cb / n * 1e3:.2f} ms CPU/frame), rr.log per frame "
          f"{n / tp:.0f} frames/s ({cp / n * 1e3:.2f} ms CPU/frame)")


if __name__ == "__main__":
    main()
