"""The IVOS region-attribute schema and VIA attribute definitions in either VIA dialect.

VIA 2 keeps attribute definitions as ``_via_attributes = {"region": {name: def},
"file": {name: def}}`` with options keyed by their label; VIA 3 keeps a flat table
``attribute = {id: {aname, anchor_id, type, desc, options: {option_id: label}, ...}}``
and stores option *ids* in region values. :class:`AttributeDef` is the neutral form both
map onto, so writers can emit either dialect and readers can turn VIA 3 ids into labels.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from ivos_bench.errors import IvosError

#: The 12 IVOS object categories.
CATEGORIES = ("apple", "banana", "bottle", "bowl", "cereal", "coffee", "jar", "medicine",
              "milk", "mug", "plate", "yogurt")
_TRAILING_DIGITS = re.compile(r"\d+$")


def category_of(instance: str) -> str:
    """The category an instance name implies: the name without its trailing digits
    (``bottle2`` -> ``bottle``; a name of digits only is its own category)."""
    return _TRAILING_DIGITS.sub("", instance) or instance


#: The region attributes IVOS reads; ``Region.category/instance/role`` come from these.
IVOS_FIELDS = ("category", "instance", "role")

#: VIA 3 attribute type ids (``_VIA_ATTRIBUTE_TYPE``) <-> VIA 2 type names.
VIA3_TYPE_IDS = {"text": 1, "checkbox": 2, "radio": 3, "dropdown": 4, "image": 5}
VIA3_TYPE_NAMES = {v: k for k, v in VIA3_TYPE_IDS.items()}
#: VIA 3 anchors of the three places an attribute can hang.
VIA3_ANCHORS = {"file": "FILE1_Z0_XY0", "region": "FILE1_Z0_XY1", "segment": "FILE1_Z2_XY0"}
VIA3_VIDEO_REGION_ANCHOR = "FILE1_Z1_XY1"

OPTION_TYPES = ("checkbox", "radio", "dropdown", "image")


def parse_attribute_map(spec: str | Mapping[str, Any] | None, *, what: str = "--attribute-map",
                        file: object | None = None) -> dict[str, str]:
    """An attribute map, IVOS field -> the VIA region attribute it is read from, from the
    CLI form ``"category=class,instance=object_id,role=kind"`` or a dataset.json object
    ``{"category": "class", ...}``; None or empty: ``{}`` (every field its own name).

    Fields are :data:`IVOS_FIELDS`; each may be given once, attribute names must be
    non-empty and no two fields may read the same attribute. Anything else raises
    :class:`IvosError` naming ``what`` (and ``file``) and the bad entry."""
    def bad(message: str) -> IvosError:
        return IvosError(f"{what}: {message}", file=file)

    pairs: list[tuple[str, Any]] = []
    if spec is None:
        return {}
    if isinstance(spec, str):
        for entry in (e.strip() for e in spec.split(",")):
            if not entry:
                continue
            if "=" not in entry:
                raise bad(f"entry {entry!r} must be FIELD=ATTRIBUTE (e.g. category=class)")
            k, v = entry.split("=", 1)
            pairs.append((k.strip(), v.strip()))
    elif isinstance(spec, Mapping):
        pairs = [(str(k), v) for k, v in spec.items()]
    else:
        raise bad(f"must be an object {{field: attribute}}, not {type(spec).__name__}")
    out: dict[str, str] = {}
    for k, v in pairs:
        if k not in IVOS_FIELDS:
            raise bad(f"unknown IVOS field {k!r} (one of {', '.join(IVOS_FIELDS)})")
        if not isinstance(v, str) or not v.strip():
            raise bad(f"field {k!r} needs a non-empty attribute name, not {v!r}")
        if k in out:
            raise bad(f"field {k!r} is given twice")
        out[k] = v.strip()
    return check_attribute_map(out, what=what, file=file)


def check_attribute_map(amap: dict[str, str], *, what: str = "--attribute-map",
                        file: object | None = None) -> dict[str, str]:
    """``amap`` itself when no two IVOS fields read the same attribute; else IvosError."""
    names = field_names(amap)
    for i, n in enumerate(names):
        if n in names[:i]:
            a, b = IVOS_FIELDS[names.index(n)], IVOS_FIELDS[i]
            raise IvosError(f"{what}: fields {a!r} and {b!r} would both read attribute {n!r}",
                            file=file)
    return amap


def merge_attribute_maps(base: Mapping[str, str], override: Mapping[str, str]) -> dict[str, str]:
    """``base`` (dataset.json) with ``override`` (the command line) winning field by field;
    checked again (:func:`check_attribute_map`)."""
    return check_attribute_map({**base, **override})


def field_names(amap: Mapping[str, str] | None) -> tuple[str, str, str]:
    """The attribute names (category, instance, role) are read from under ``amap``."""
    m = amap or {}
    cat, inst, role = (m.get(f, f) for f in IVOS_FIELDS)
    return cat, inst, role


@dataclass(frozen=True)
class AttributeDef:
    """One attribute definition. ``anchor`` is ``region``, ``file`` or ``segment``;
    ``type`` a VIA 2 type name; ``options`` maps option label -> description (ordered);
    ``default`` is the default label(s) or text."""

    name: str
    anchor: str = "region"
    type: str = "text"
    description: str = ""
    options: dict[str, str] = field(default_factory=dict)
    default: tuple[str, ...] = ()


def ivos_attribute_defs() -> list[AttributeDef]:
    """The IVOS schema: category (dropdown of the 12 categories), instance (text), role
    (radio object/human/distractor)."""
    return [
        AttributeDef("category", "region", "dropdown", "object category",
                     {c: "" for c in CATEGORIES}),
        AttributeDef("instance", "region", "text",
                     "instance name: category + digits, e.g. bottle2 (may be empty for humans)"),
        AttributeDef("role", "region", "radio",
                     "object: the taught/manipulated object; human: hand, arm or person; "
                     "distractor: any other object",
                     {"object": "", "human": "", "distractor": ""}, ("object",)),
    ]


def _str(value: Any) -> str:
    return value if isinstance(value, str) else ("" if value is None else str(value))


def _via2_def(name: str, anchor: str, d: Any) -> AttributeDef:
    if not isinstance(d, dict):
        return AttributeDef(str(name), anchor)
    kind = _str(d.get("type")) or "text"
    opts = d.get("options")
    options = {str(k): _str(v) for k, v in opts.items()} if isinstance(opts, dict) else {}
    default: tuple[str, ...] = ()
    dflt = d.get("default_options")
    if isinstance(dflt, dict):
        default = tuple(str(k) for k, v in dflt.items() if v)
    elif isinstance(d.get("default_value"), str) and d["default_value"]:
        default = (d["default_value"],)
    return AttributeDef(str(name), anchor, kind, _str(d.get("description")), options, default)


def _via3_anchor(anchor_id: str) -> str:
    if anchor_id.endswith("XY0"):
        return "segment" if "_Z2_" in anchor_id or "_Z1_" in anchor_id else "file"
    return "region"


def via3_attribute_table(schema: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """The usable entries of a VIA 3 ``attribute`` table (id -> definition dict)."""
    return {str(k): v for k, v in schema.items() if isinstance(v, dict) and "aname" in v}


def is_via3_schema(schema: dict[str, Any]) -> bool:
    """Whether ``schema`` is a VIA 3 attribute table rather than VIA 2 ``_via_attributes``."""
    return bool(via3_attribute_table(schema)) and not ({"region", "file"} & set(schema))


def defs_from_schema(schema: dict[str, Any]) -> list[AttributeDef]:
    """Attribute definitions from a VIA 2 ``_via_attributes`` or a VIA 3 ``attribute`` table."""
    out: list[AttributeDef] = []
    if is_via3_schema(schema):
        for d in via3_attribute_table(schema).values():
            type_id = d.get("type")
            kind = VIA3_TYPE_NAMES.get(type_id, "text") if isinstance(type_id, int) else "text"
            opts = d.get("options")
            options = {_str(v): "" for v in opts.values()} if isinstance(opts, dict) else {}
            dflt = d.get("default_option_id")
            default: tuple[str, ...] = ()
            if isinstance(opts, dict) and isinstance(dflt, str) and dflt in opts:
                default = (_str(opts[dflt]),)
            out.append(AttributeDef(_str(d.get("aname")), _via3_anchor(_str(d.get("anchor_id"))),
                                    kind, _str(d.get("desc")), options, default))
        return out
    for anchor in ("region", "file"):
        section = schema.get(anchor)
        if isinstance(section, dict):
            out.extend(_via2_def(name, anchor, d) for name, d in section.items())
    return out


def complete_defs(defs: Iterable[AttributeDef],
                  observed: dict[str, dict[str, list[Any]]]) -> list[AttributeDef]:
    """``defs`` plus a text definition for every observed attribute name they lack, with
    option lists extended by observed option values (so every value has an option id).

    ``observed`` maps anchor -> attribute name -> values in order of appearance.
    """
    out: list[AttributeDef] = []
    seen: set[tuple[str, str]] = set()
    for d in defs:
        if (d.anchor, d.name) in seen:
            continue
        seen.add((d.anchor, d.name))
        if d.type in OPTION_TYPES:
            options = dict(d.options)
            for v in observed.get(d.anchor, {}).get(d.name, []):
                for label in option_labels(v):
                    options.setdefault(label, "")
            d = AttributeDef(d.name, d.anchor, d.type, d.description, options, d.default)
        out.append(d)
    for anchor in ("region", "file", "segment"):
        for name in observed.get(anchor, {}):
            if (anchor, name) not in seen:
                seen.add((anchor, name))
                out.append(AttributeDef(name, anchor))
    return out


def option_labels(value: Any) -> list[str]:
    """The option labels an attribute value selects: a label string, or VIA 2 checkbox
    ``{label: true}``."""
    if isinstance(value, str):
        return [value] if value else []
    if isinstance(value, dict):
        return [str(k) for k, v in value.items() if v]
    return []


def via2_attributes(defs: Iterable[AttributeDef]) -> dict[str, dict[str, Any]]:
    """VIA 2 ``_via_attributes`` for ``defs`` (segment attributes have no VIA 2 form)."""
    out: dict[str, dict[str, Any]] = {"region": {}, "file": {}}
    for d in defs:
        if d.anchor not in out:
            continue
        entry: dict[str, Any] = {"type": d.type, "description": d.description}
        if d.type in OPTION_TYPES:
            entry["options"] = dict(d.options)
            entry["default_options"] = {k: True for k in d.default}
        else:
            entry["default_value"] = d.default[0] if d.default else ""
        out[d.anchor][d.name] = entry
    return out


def via3_attributes(defs: Iterable[AttributeDef], video: bool = False
                    ) -> tuple[dict[str, dict[str, Any]], dict[tuple[str, str], str]]:
    """A VIA 3 ``attribute`` table for ``defs`` and the (anchor, name) -> attribute id map.

    Ids are ``"1", "2", ...`` in definition order; option ids ``"0", "1", ...`` in option
    order. ``video`` anchors region attributes on video frames (``FILE1_Z1_XY1``).
    """
    table: dict[str, dict[str, Any]] = {}
    ids: dict[tuple[str, str], str] = {}
    for i, d in enumerate(defs, start=1):
        aid = str(i)
        ids[(d.anchor, d.name)] = aid
        anchor = VIA3_VIDEO_REGION_ANCHOR if (video and d.anchor == "region") \
            else VIA3_ANCHORS[d.anchor]
        options = {str(j): label for j, label in enumerate(d.options)} \
            if d.type in OPTION_TYPES else {}
        default_id = ""
        if d.default and d.type in OPTION_TYPES:
            labels = list(d.options)
            if d.default[0] in labels:
                default_id = str(labels.index(d.default[0]))
        table[aid] = {"aname": d.name, "anchor_id": anchor, "type": VIA3_TYPE_IDS.get(d.type, 1),
                      "desc": d.description, "options": options, "default_option_id": default_id}
    return table, ids


def via3_value_to_label(definition: dict[str, Any], value: Any) -> Any:
    """A VIA 3 ``av`` value as a label: option id -> label (checkbox ids "a,b" ->
    ``{label: True}``); text values unchanged; ids not among the options kept as they are."""
    opts = definition.get("options")
    kind = definition.get("type")
    if not isinstance(opts, dict) or not opts or not isinstance(value, str):
        return value
    if kind == VIA3_TYPE_IDS["checkbox"]:
        return {_str(opts.get(i, i)): True for i in value.split(",") if i != ""}
    if kind in (VIA3_TYPE_IDS["radio"], VIA3_TYPE_IDS["dropdown"], VIA3_TYPE_IDS["image"]):
        return _str(opts[value]) if value in opts else value
    return value


def label_to_via3_value(d: AttributeDef, value: Any) -> Any:
    """An attribute value (label, or VIA 2 checkbox dict) as the VIA 3 ``av`` value."""
    if d.type not in OPTION_TYPES:
        return value
    labels = list(d.options)
    if d.type == "checkbox":
        return ",".join(str(labels.index(x)) for x in option_labels(value) if x in labels)
    if isinstance(value, str) and value in labels:
        return str(labels.index(value))
    return value
