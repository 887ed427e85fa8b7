"""The benchmark's vocabularies, defined once: protocols, layouts, executors, synthetic
presets and the score keys with how each is computed.

A leaf module (stdlib only): the library, the CLI's click choices, the leaderboard schema
and the docs all name these tuples instead of spelling the values again. Adding a
protocol, a layout or a score starts here (docs/ARCHITECTURE.md, "Where to add things").
"""

from __future__ import annotations

from dataclasses import dataclass

#: The benchmark protocols (their rules: ``ivos_bench/data/splits/protocols-v1.json``,
#: docs/protocols.md).
PROTOCOLS: tuple[str, ...] = ("hri", "unsupervised", "semi-supervised")
#: On-disk dataset layouts (docs/data-layout.md); ``ivos_bench.layouts`` loads each.
LAYOUTS: tuple[str, ...] = ("raw", "release", "davis", "fbms")
#: Where the units of a run execute (``ivos_bench.harness.executors``).
EXECUTORS: tuple[str, ...] = ("local", "dask")
#: What ``ivos-bench convert`` writes a VIA file as (``ivos_bench.annotations.convert``).
CONVERT_TARGETS: tuple[str, ...] = ("via1", "via2", "via3", "coco")
#: What ``ivos-bench export`` writes an index as (``ivos_bench.index.export``).
EXPORT_FORMATS: tuple[str, ...] = ("davis", "coco", "youtube-vis")
#: Which frames ``export --to davis`` writes to JPEGImages (``ivos_bench.index.davis_export``):
#: the annotated ones (what the official DAVIS evaluators can read) or every frame.
DAVIS_FRAMES: tuple[str, ...] = ("annotated", "all")
#: How a results folder names its sequence folders (``ivos_bench.evaluate.results``):
#: detected, the sequence id as a path, or the flat DAVIS name of an export.
RESULT_NAMES: tuple[str, ...] = ("auto", "nested", "davis")
#: VIA versions and file formats the writers produce (the readers take every version).
VIA_VERSIONS: tuple[int, ...] = (1, 2, 3)
VIA_FORMATS: tuple[str, ...] = ("json", "csv")
#: Sizes of the synthetic world (``ivos_bench.synth.presets.PRESETS`` defines each).
SYNTH_PRESETS: tuple[str, ...] = ("tiny", "small", "medium", "train", "full")
#: Appearance styles of the synthetic world (``ivos_bench.synth.styles.STYLES``); the
#: ``heldout-*`` ones are never for training or for choosing settings.
SYNTH_STYLES: tuple[str, ...] = ("standard", "varied", "heldout-tiles", "heldout-dim")
#: The presets ``ivos-bench demo`` offers (``full`` takes hours on a laptop).
DEMO_PRESETS: tuple[str, ...] = ("tiny", "small", "medium")
#: Which entries ``leaderboard show|render`` read (``ivos_bench.leaderboard.folders``): the
#: shipped ones merged with the user's folder, only the shipped ones, only the folder's.
LEADERBOARD_ENTRIES: tuple[str, ...] = ("all", "shipped", "folder")
#: The IVOS teaching sessions' transformations and illuminations, the
#: ``<transformation>`` and ``<illumination>`` folders of the raw layout
#: (docs/data-layout.md, "Path components").
TRANSFORMATIONS: tuple[str, ...] = ("translation", "scale", "planar_rotation",
                                    "out_of_plane_rotation", "non_rigid")
ILLUMINATIONS: tuple[str, ...] = ("daylight", "indoor")
#: The robot arms the viewer draws in 3D (``ivos-bench view --robot-model``), by full name
#: and by short alias, in the same order (``ivos_bench.trajectory.kinematics.MODELS``
#: defines each). The first is IVOS's robot (docs/data-layout.md, ``session.json``).
ROBOT_MODELS: tuple[str, ...] = ("KUKA LBR iiwa 14 R820", "KUKA LBR iiwa 7 R800")
ROBOT_MODEL_ALIASES: tuple[str, ...] = ("iiwa14", "iiwa7")

#: Metric families: which aggregation computes a score (``ivos_bench.evaluate.aggregate``).
DAVIS, IVOS, FBMS = "davis", "ivos", "fbms"


@dataclass(frozen=True)
class ScoreKey:
    """One score of a split. ``key``: its name in leaderboard entries; ``column``: its
    column in the evaluation's global table (``global_results.csv``); ``metric``: the
    family whose aggregation computes it; ``protocols``: the protocols whose measured
    entries record it; ``lower_is_better``: ranking direction; ``signed``: a decay, in
    [-100, 100] percent (others in [0, 100]); ``shown``: printed in the summary table of
    ``ivos-bench evaluate`` (every key is in the written tables)."""

    key: str
    column: str
    metric: str
    description: str
    protocols: tuple[str, ...] = PROTOCOLS
    lower_is_better: bool = False
    signed: bool = False
    shown: bool = True


def _davis(key: str, description: str, decay: bool = False) -> ScoreKey:
    return ScoreKey(key, key, DAVIS, description, lower_is_better=decay, signed=decay)


#: Every score key, in the leaderboard's column order. Within a family the order is the
#: family's column order in the evaluation tables (DAVIS: as davis2017-evaluation writes).
SCORES: tuple[ScoreKey, ...] = (
    ScoreKey("mIoU", "mIoU", IVOS, "IVOS mIoU: per-frame IoU averaged per sequence, then "
             "over sequences"),
    _davis("J&F-Mean", "DAVIS: (J-Mean + F-Mean) / 2"),
    _davis("J-Mean", "DAVIS region similarity J, mean over frames, averaged over objects"),
    _davis("J-Recall", "DAVIS: fraction of frames with J > 0.5, averaged over objects"),
    _davis("J-Decay", "DAVIS: mean J of the first of 4 frame bins minus that of the last",
           decay=True),
    _davis("F-Mean", "DAVIS boundary F-measure, mean over frames, averaged over objects"),
    _davis("F-Recall", "DAVIS: fraction of frames with F > 0.5, averaged over objects"),
    _davis("F-Decay", "DAVIS: mean F of the first of 4 frame bins minus that of the last",
           decay=True),
    ScoreKey("P", "FBMS-Precision", FBMS, "FBMS pixel precision, mean over object-frames",
             protocols=("unsupervised",), shown=False),
    ScoreKey("R", "FBMS-Recall", FBMS, "FBMS pixel recall, mean over object-frames",
             protocols=("unsupervised",), shown=False),
    ScoreKey("F", "FBMS-F", FBMS, "FBMS F-measure of P and R", protocols=("unsupervised",)),
)
#: The keys of :data:`SCORES`, in order.
SCORE_KEYS: tuple[str, ...] = tuple(s.key for s in SCORES)
#: Keys ranked lower-is-better (the decays).
LOWER_IS_BETTER: frozenset[str] = frozenset(s.key for s in SCORES if s.lower_is_better)


def scores_of(metric: str) -> tuple[ScoreKey, ...]:
    """The score keys of one metric family, in its column order."""
    return tuple(s for s in SCORES if s.metric == metric)


def score_key(key: str) -> ScoreKey:
    """The :class:`ScoreKey` named ``key``; KeyError naming the known keys otherwise."""
    for s in SCORES:
        if s.key == key:
            return s
    raise KeyError(f"unknown score key {key!r} (known: {', '.join(SCORE_KEYS)})")
