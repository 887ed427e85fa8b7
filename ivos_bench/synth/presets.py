"""Presets of the synthetic world: how big it is (``tiny`` for tests, ``small`` for the
demo, ``medium`` with twice its taught instances and tasks, ``train`` with four times
small's DAVIS videos (what the bundled MotAdapt weights are trained on), ``full`` with the
paper's counts)."""

from __future__ import annotations

from dataclasses import dataclass, replace

from ivos_bench.synth.scenes import TASKS, TRANSFORMATIONS


@dataclass(frozen=True)
class Preset:
    """Sizes and counts of one world.

    ``instances`` name every instance (category + digits); ``annotated`` those whose
    teaching sessions carry masks (None: all). ``tasks`` lists (task, actor, session).
    Frame sizes are (height, width) in pixels; ``fps`` frames/s;
    ``task_annotate_every``: every k-th task frame is annotated (frame 0 always).
    """

    name: str
    size: tuple[int, int]
    instances: tuple[str, ...]
    transformations: tuple[str, ...]
    illuminations: tuple[str, ...]
    teach_frames: int
    tasks: tuple[tuple[str, str, str], ...]
    task_frames: int
    task_objects: int
    task_annotate_every: int
    distractors: int
    davis_train: int
    davis_val: int
    davis_frames: int
    davis_size: tuple[int, int]
    annotated: tuple[str, ...] | None = None
    fps: float = 15.0
    task_fps: float = 10.0
    jpeg_quality: int = 90


def _names(counts: dict[str, int]) -> tuple[str, ...]:
    return tuple(f"{c}{k}" for c, n in counts.items() for k in range(1, n + 1))


_FULL_COUNTS = {"apple": 3, "banana": 2, "bottle": 4, "bowl": 5, "cereal": 2, "coffee": 2,
                "jar": 3, "medicine": 2, "milk": 2, "mug": 6, "plate": 3, "yogurt": 2}
_FULL = _names(_FULL_COUNTS)
_FULL_ANNOTATED = (*(n for n in _FULL if n.rstrip("0123456789") in ("bottle", "bowl", "mug")),
                   "apple1", "banana1", "cereal1", "jar1", "milk1")

_SMALL = Preset(
    name="small", size=(240, 320),
    instances=("bottle1", "bottle2", "bowl1", "mug1", "mug2", "banana1"),
    transformations=TRANSFORMATIONS, illuminations=("daylight", "indoor"),
    teach_frames=16,
    tasks=tuple((t, a, "s01") for t in TASKS for a in ("human", "robot")),
    task_frames=20, task_objects=3, task_annotate_every=2, distractors=2,
    davis_train=40, davis_val=10, davis_frames=10, davis_size=(240, 320))

PRESETS: dict[str, Preset] = {
    "tiny": Preset(
        name="tiny", size=(120, 160), instances=("bottle1", "mug1"),
        transformations=("translation", "scale"), illuminations=("daylight", "indoor"),
        teach_frames=6, tasks=(("pouring", "human", "s01"), ("stirring", "robot", "s01")),
        task_frames=6, task_objects=2, task_annotate_every=2, distractors=1,
        davis_train=2, davis_val=1, davis_frames=4, davis_size=(120, 160)),
    "small": _SMALL,
    "medium": Preset(
        name="medium", size=(240, 320),
        instances=("bottle1", "bottle2", "bowl1", "mug1", "mug2", "banana1",
                   "apple1", "cereal1", "jar1", "milk1", "bowl2", "mug3"),
        transformations=TRANSFORMATIONS, illuminations=("daylight", "indoor"),
        teach_frames=16,
        tasks=tuple((t, a, s) for t in TASKS for a in ("human", "robot") for s in ("s01", "s02")),
        task_frames=20, task_objects=3, task_annotate_every=2, distractors=2,
        davis_train=40, davis_val=10, davis_frames=10, davis_size=(240, 320)),
    # MotAdapt's training world (docs/motadapt.md): small with 4x its DAVIS videos
    "train": replace(_SMALL, name="train", davis_train=160),
    "full": Preset(
        name="full", size=(480, 640), instances=_FULL, annotated=_FULL_ANNOTATED,
        transformations=TRANSFORMATIONS, illuminations=("daylight", "indoor"),
        teach_frames=60,
        tasks=tuple((t, a, f"s{k:02d}") for t in TASKS for a in ("human", "robot")
                    for k in range(1, 8)),
        task_frames=80, task_objects=3, task_annotate_every=1, distractors=3,
        davis_train=60, davis_val=20, davis_frames=40, davis_size=(480, 854)),
}


def get_preset(name: str) -> Preset:
    """The preset called ``name``; KeyError lists the known ones."""
    if name not in PRESETS:
        raise KeyError(f"unknown preset {name!r} (known: {', '.join(PRESETS)})")
    return PRESETS[name]
