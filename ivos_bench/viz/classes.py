"""Stable class ids and colours for everything drawn as a segmentation in rerun.

Pure Python, no rerun import. A class id is a rerun ``ClassId`` (u16) and depends only on
names (for unnamed objects, on the label value), never on the sequence or on the order
things are logged, so the same instance has the same id and colour in every sequence, run
and recording (docs/viewer.md):

=============  ===========================================================
id             meaning
=============  ===========================================================
0              background
1              void / ignored (255 in ground truth; ignored pseudo-label pixels)
2, 3           pseudo-label negative, positive
4              foreground of a prediction that names no object (0/255 masks)
7, 8           two runs compared: foreground of run A only, of run B only
10, 11, 12     roles ``object``, ``human``, ``distractor``
13, 14, 15     a run's errors against the ground truth: correct, false positive, false negative
20 + n         unnamed object with label value n (1..79; DAVIS objects), DAVIS palette colour
100 + k        category k of :data:`CATEGORIES` (1-based: apple 101 ... yogurt 112)
200..999       any other category: ``200 + crc32(name) % 800``
1000+100k+n    instance of known category k with trailing number n < 100 (bottle2 -> 1302)
2300..65535    any other instance: ``2300 + crc32(name) % 63236``
=============  ===========================================================

Hashed ids can collide (two unknown names, same id); the label then shows the first name
registered in the annotation context. Colours: a fixed hue per known category (instances
of a category share its hue and differ in lightness), hashed hues for other names. Within
one sequence an instance that is only a distractor there is drawn greyed out and labelled
``<name> (distractor)`` (its id is unchanged), so the taught or manipulated object stands
out from humans (violet) and distractors (grey-blue).
"""

from __future__ import annotations

import colorsys
import functools
import re
import zlib
from dataclasses import dataclass

#: The IVOS categories in their fixed order (their class id is 100 + position, 1-based).
CATEGORIES: tuple[str, ...] = ("apple", "banana", "bottle", "bowl", "cereal", "coffee", "jar",
                               "medicine", "milk", "mug", "plate", "yogurt")

BACKGROUND = 0
VOID = 1
PSEUDO_NEGATIVE = 2
PSEUDO_POSITIVE = 3
FOREGROUND = 4
#: Two runs' predictions compared (ivos_bench.viz.compare_log): foreground of only run A
#: (the first ``--run``) / only run B.
ONLY_A = 7
ONLY_B = 8
ROLE_IDS: dict[str, int] = {"object": 10, "human": 11, "distractor": 12}
CORRECT = 13
FALSE_POSITIVE = 14
FALSE_NEGATIVE = 15
#: Grey-blue that distractors are blended towards, and how much of their own colour stays.
_DISTRACTOR_GREY = (120, 132, 150)
_DISTRACTOR_KEEP = 0.3

_FIXED: dict[int, tuple[str, tuple[int, int, int]]] = {
    BACKGROUND: ("background", (0, 0, 0)),
    VOID: ("void", (128, 128, 128)),
    PSEUDO_NEGATIVE: ("pseudo-label negative", (220, 40, 40)),
    PSEUDO_POSITIVE: ("pseudo-label positive", (40, 200, 60)),
    FOREGROUND: ("foreground", (255, 200, 0)),
    ONLY_A: ("only run A", (230, 60, 200)),
    ONLY_B: ("only run B", (0, 190, 230)),
    ROLE_IDS["object"]: ("object", (255, 140, 0)),
    ROLE_IDS["human"]: ("human", (190, 80, 255)),
    ROLE_IDS["distractor"]: ("distractor", _DISTRACTOR_GREY),
    CORRECT: ("correct", (40, 210, 80)),
    FALSE_POSITIVE: ("false positive", (255, 40, 40)),
    FALSE_NEGATIVE: ("false negative", (40, 130, 255)),
}

_ANON_BASE, _ANON_MAX = 20, 79
_UNKNOWN_CATEGORY_BASE, _UNKNOWN_CATEGORY_SPAN = 200, 800
_INSTANCE_BASE = 1000
_UNKNOWN_INSTANCE_BASE = 2300
_UNKNOWN_INSTANCE_SPAN = 65536 - _UNKNOWN_INSTANCE_BASE
_TRAILING_NUMBER = re.compile(r"^(.*?)(\d+)$")


@dataclass(frozen=True)
class ClassInfo:
    """One entry of the annotation context: id, label and RGB colour."""

    id: int
    label: str
    color: tuple[int, int, int]


def _crc(name: str) -> int:
    return zlib.crc32(name.encode("utf-8"))


def _hsv(h: float, s: float, v: float) -> tuple[int, int, int]:
    r, g, b = colorsys.hsv_to_rgb(h % 1.0, s, v)
    return round(r * 255), round(g * 255), round(b * 255)


def _split_instance(instance: str) -> tuple[str, int | None]:
    m = _TRAILING_NUMBER.match(instance)
    return (m.group(1), int(m.group(2))) if m else (instance, None)


def category_class_id(category: str) -> int:
    """Class id of a category name (fixed for :data:`CATEGORIES`, hashed otherwise)."""
    if category in CATEGORIES:
        return 100 + CATEGORIES.index(category) + 1
    return _UNKNOWN_CATEGORY_BASE + _crc(category) % _UNKNOWN_CATEGORY_SPAN


def instance_class_id(instance: str) -> int:
    """Class id of an instance name (``bottle2`` -> 1302; hashed for other names)."""
    category, number = _split_instance(instance)
    if category in CATEGORIES and number is not None and number < 100:
        return _INSTANCE_BASE + 100 * (CATEGORIES.index(category) + 1) + number
    return _UNKNOWN_INSTANCE_BASE + _crc(instance) % _UNKNOWN_INSTANCE_SPAN


def object_label(object_id: int, instance: object) -> str:
    """How an object is named in entity paths and legends: its instance, else ``object<N>``."""
    if isinstance(instance, str) and instance:
        return instance
    return f"object{int(object_id)}"


def _name(value: object) -> str | None:
    return value if isinstance(value, str) and value else None


def object_class_id(instance: str | None, category: str | None, role: str | None,
                    object_id: int | None = None) -> int:
    """The class of an annotated object: its instance, else its category; an unnamed
    ``human`` or ``distractor`` gets its role's id; any other unnamed object its label
    value's id ``20 + object_id`` (so DAVIS objects 1, 2 differ), else the role ``object``,
    else :data:`FOREGROUND`. Missing values may be None, "" or NaN (pandas)."""
    instance, category, role = _name(instance), _name(category), _name(role)
    if instance:
        return instance_class_id(instance)
    if category:
        return category_class_id(category)
    if role in ("human", "distractor"):
        return ROLE_IDS[role]
    if object_id is not None and 1 <= object_id <= _ANON_MAX:
        return _ANON_BASE + object_id
    if role in ROLE_IDS:
        return ROLE_IDS[role]
    return FOREGROUND


@functools.lru_cache(maxsize=1)
def _palette() -> tuple[int, ...]:
    from ivos_bench.png import davis_palette

    return tuple(davis_palette())


def davis_color(n: int) -> tuple[int, int, int]:
    """Colour ``n`` (0..255) of the DAVIS/PASCAL VOC palette, as DAVIS tools draw object n."""
    pal = _palette()
    return pal[3 * n], pal[3 * n + 1], pal[3 * n + 2]


def category_color(category: str) -> tuple[int, int, int]:
    """RGB colour of a category: fixed hue for known ones, hashed hue otherwise."""
    if category in CATEGORIES:
        return _hsv(CATEGORIES.index(category) / len(CATEGORIES), 0.85, 0.95)
    return _hsv((_crc(category) % 360) / 360.0, 0.7, 0.9)


def instance_color(instance: str) -> tuple[int, int, int]:
    """RGB colour of an instance: its category's hue, lightness varying with its number."""
    category, number = _split_instance(instance)
    if category in CATEGORIES and number is not None:
        h = CATEGORIES.index(category) / len(CATEGORIES)
        # Seven visibly different saturation/value steps within one hue, all vivid enough
        # to read over a frame.
        step = number % 7
        return _hsv(h + 0.015 * step, 1.0 - 0.07 * step, 0.78 + 0.035 * step)
    return _hsv((_crc(instance) % 360) / 360.0, 0.8, 0.9)


def distractor_color(color: tuple[int, int, int]) -> tuple[int, int, int]:
    """A colour greyed out for a distractor: mostly grey-blue, a trace of its own hue."""
    return (round(_DISTRACTOR_KEEP * color[0] + (1 - _DISTRACTOR_KEEP) * _DISTRACTOR_GREY[0]),
            round(_DISTRACTOR_KEEP * color[1] + (1 - _DISTRACTOR_KEEP) * _DISTRACTOR_GREY[1]),
            round(_DISTRACTOR_KEEP * color[2] + (1 - _DISTRACTOR_KEEP) * _DISTRACTOR_GREY[2]))


def fixed_classes() -> list[ClassInfo]:
    """The name-independent entries (background, void, pseudo-labels, foreground, run
    disagreement, roles, unnamed objects)."""
    fixed = [ClassInfo(i, label, color) for i, (label, color) in sorted(_FIXED.items())]
    return fixed + [ClassInfo(_ANON_BASE + n, f"object {n}", davis_color(n))
                    for n in range(1, _ANON_MAX + 1)]


def _entry(cid: int, name: str, color: tuple[int, int, int], distractor: bool) -> ClassInfo:
    if distractor:
        return ClassInfo(cid, f"{name} (distractor)", distractor_color(color))
    return ClassInfo(cid, name, color)


def class_table(instances: list[str] | tuple[str, ...] = (),
                categories: list[str] | tuple[str, ...] = (),
                distractors: set[str] | frozenset[str] = frozenset()) -> list[ClassInfo]:
    """The annotation context for the given names: the fixed entries, every known category,
    and the given categories and instances; sorted by id, first name wins on a collision.
    Names in ``distractors`` (instances or categories that are only distractors in the
    sequence) are greyed out and labelled ``<name> (distractor)``."""
    table: dict[int, ClassInfo] = {c.id: c for c in fixed_classes()}
    for category in (*CATEGORIES, *sorted(set(categories))):
        cid = category_class_id(category)
        table.setdefault(cid, _entry(cid, category, category_color(category),
                                     category in distractors))
    for instance in sorted(set(instances)):
        cid = instance_class_id(instance)
        table.setdefault(cid, _entry(cid, instance, instance_color(instance),
                                     instance in distractors))
    return [table[k] for k in sorted(table)]
