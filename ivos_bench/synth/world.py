"""The plan of a synthetic world: which sequences exist and what is in each, decided
from (preset, seed) alone, before anything is rendered."""

from __future__ import annotations

from dataclasses import dataclass

from ivos_bench.synth.presets import Preset
from ivos_bench.synth.shapes import stable_rng

CATEGORIES = ("apple", "banana", "bottle", "bowl", "cereal", "coffee", "jar", "medicine",
              "milk", "mug", "plate", "yogurt")
#: Categories the IVOS release's task masks know (semantic ids: bottle 3-6, bowl 7-11,
#: mug 12-18), so the only ones that stand on the task table.
TASK_CATEGORIES = ("bottle", "bowl", "mug")
SEMANTIC_BASE = {"bottle": 3, "bowl": 7, "mug": 12}
SEMANTIC_COUNT = {"bottle": 4, "bowl": 5, "mug": 7}


def category_of(instance: str) -> str:
    """Category = instance name without its trailing digits."""
    return instance.rstrip("0123456789")


def instance_number(instance: str) -> int:
    """The trailing digits of an instance name (1 when there are none)."""
    digits = instance[len(category_of(instance)):]
    return int(digits) if digits else 1


@dataclass(frozen=True)
class TeachingSpec:
    """One teaching session."""

    category: str
    instance: str
    transformation: str
    illumination: str
    annotated: bool
    distractors: tuple[tuple[str, str], ...]

    @property
    def path(self) -> str:
        """Folder relative to the raw dataset root."""
        return f"teaching/{self.category}/{self.instance}/{self.transformation}/{self.illumination}"


@dataclass(frozen=True)
class TaskSpec:
    """One manipulation task session: ``objects`` (category, instance) on the table."""

    task: str
    actor: str
    session: str
    objects: tuple[tuple[str, str], ...]
    manipulated: str

    @property
    def path(self) -> str:
        """Folder relative to the raw dataset root."""
        return f"tasks/{self.task}/{self.actor}/{self.session}"


@dataclass(frozen=True)
class DavisSpec:
    """One DAVIS-style video."""

    name: str
    split: str
    num_objects: int


def plan_teaching(preset: Preset, seed: int) -> list[TeachingSpec]:
    """Every teaching session: each instance x transformation x illumination."""
    specs = []
    for inst in preset.instances:
        cat = category_of(inst)
        others = [c for c in CATEGORIES if c != cat]
        for tr in preset.transformations:
            for ill in preset.illuminations:
                rng = stable_rng(seed, "distractors", inst, tr, ill)
                cats = rng.choice(len(others), size=min(preset.distractors, len(others)),
                                  replace=False)
                dis = tuple((others[int(k)], f"{others[int(k)]}{int(rng.integers(1, 3))}")
                            for k in cats)
                annotated = preset.annotated is None or inst in preset.annotated
                specs.append(TeachingSpec(cat, inst, tr, ill, annotated, dis))
    return specs


def plan_tasks(preset: Preset, seed: int) -> list[TaskSpec]:
    """Every task session; the manipulated instance cycles through the world's bottle,
    bowl and mug instances, the other table objects are drawn from them."""
    pool = sorted(i for i in preset.instances if category_of(i) in TASK_CATEGORIES)
    if not pool:
        return []
    specs = []
    for k, (task, actor, session) in enumerate(preset.tasks):
        manipulated = pool[k % len(pool)]
        rest = [i for i in pool if i != manipulated]
        rng = stable_rng(seed, "task-objects", task, actor, session)
        n = min(preset.task_objects - 1, len(rest))
        picks = [rest[int(j)] for j in rng.choice(len(rest), size=n, replace=False)] if n else []
        objects = tuple((category_of(i), i) for i in [manipulated, *picks])
        specs.append(TaskSpec(task, actor, session, objects, manipulated))
    return specs


def plan_davis(preset: Preset, seed: int) -> list[DavisSpec]:
    """The DAVIS-style training and validation videos (1-3 primary objects each)."""
    specs = []
    for split, count in (("train", preset.davis_train), ("val", preset.davis_val)):
        for k in range(count):
            name = f"{split}{k:03d}"
            u = stable_rng(seed, "davis-objects", name).random()
            specs.append(DavisSpec(name, split, 1 if u < 0.5 else (2 if u < 0.85 else 3)))
    return specs
