"""``--param key=value`` parsing and validation against a segmenter's ``Config`` dataclass.

Supported field types: ``int``, ``float``, ``bool``, ``str``, ``Literal[...]``, ``Enum``
subclasses, ``tuple[T, ...]`` / ``tuple[T1, T2]`` and ``X | None``. A value is either the
command-line text (``"0.5"``, ``"true"``, ``"1,2,3"``, ``"none"``) or, from the library, a
Python value of the right type. Unknown keys and bad values raise :class:`IvosError`
listing the valid keys and their types.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import types
import typing
from collections.abc import Iterable, Mapping
from typing import Any, Literal, Union, get_args, get_origin

from ivos_bench.errors import IvosError

_TRUE = {"1", "true", "yes", "on", "y", "t"}
_FALSE = {"0", "false", "no", "off", "n", "f"}
_NONE = {"none", "null", ""}


class _BadValue(ValueError):
    pass


def field_types(config_cls: type) -> dict[str, Any]:
    """Field name -> resolved type annotation of a Config dataclass."""
    try:
        hints = typing.get_type_hints(config_cls)
    except Exception as exc:
        raise IvosError(f"cannot resolve the field types of {config_cls.__qualname__}: "
                        f"{exc}") from exc
    return {f.name: hints.get(f.name, Any) for f in dataclasses.fields(config_cls) if f.init}


def type_name(tp: Any) -> str:
    """A short human name of a field type: ``float``, ``one of 'a', 'b'``, ``tuple of int``."""
    origin = get_origin(tp)
    if tp is Any:
        return "any"
    if origin is Literal:
        return "one of " + ", ".join(repr(a) for a in get_args(tp))
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        return "one of " + ", ".join(repr(m.value if _plain(m.value) else m.name) for m in tp)
    if origin in (Union, types.UnionType):
        members = [a for a in get_args(tp) if a is not type(None)]
        inner = " or ".join(type_name(a) for a in members)
        return f"{inner} or none" if len(members) < len(get_args(tp)) else inner
    if origin is tuple:
        args = get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return f"tuple of {type_name(args[0])}"
        return "tuple (" + ", ".join(type_name(a) for a in args) + ")"
    return getattr(tp, "__name__", str(tp))


def _plain(v: Any) -> bool:
    return isinstance(v, (str, int, float, bool))


def _split_items(text: str) -> list[str]:
    text = text.strip()
    if len(text) >= 2 and text[0] + text[-1] in ("()", "[]"):
        text = text[1:-1]
    return [t.strip() for t in text.split(",")] if text.strip() else []


def coerce(tp: Any, value: Any) -> Any:
    """``value`` (text or Python value) as type ``tp``; raises ``_BadValue``."""
    origin = get_origin(tp)
    if tp is Any:
        return value
    if origin in (Union, types.UnionType):
        args = get_args(tp)
        if type(None) in args and (value is None or (isinstance(value, str)
                                                      and value.strip().lower() in _NONE)):
            return None
        for arg in (a for a in args if a is not type(None)):
            try:
                return coerce(arg, value)
            except _BadValue:
                continue
        raise _BadValue(f"expected {type_name(tp)}")
    if origin is Literal:
        for option in get_args(tp):
            if value == option or (isinstance(value, str) and not isinstance(option, str)
                                   and value.strip() == str(option)):
                return option
        raise _BadValue(f"expected {type_name(tp)}")
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        if isinstance(value, tp):
            return value
        for member in tp:
            if value == member.value or value == member.name or (
                    isinstance(value, str) and value.strip() in (str(member.value), member.name)):
                return member
        raise _BadValue(f"expected {type_name(tp)}")
    if origin is tuple:
        args = get_args(tp)
        items: list[Any]
        if isinstance(value, str):
            items = _split_items(value)
        elif isinstance(value, (list, tuple)):
            items = list(value)
        else:
            items = [value]
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(coerce(args[0], v) for v in items)
        if len(items) != len(args):
            raise _BadValue(f"expected {len(args)} comma-separated values ({type_name(tp)})")
        return tuple(coerce(a, v) for a, v in zip(args, items, strict=True))
    if tp is bool:
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.strip().lower() in _TRUE | _FALSE:
            return value.strip().lower() in _TRUE
        raise _BadValue("expected a bool (true/false, yes/no, 1/0)")
    if tp is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        if isinstance(value, str):
            try:
                return int(value.strip(), 10)
            except ValueError:
                pass
        raise _BadValue("expected an int")
    if tp is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            number = float(value)
        elif isinstance(value, str):
            try:
                number = float(value.strip())
            except ValueError:
                raise _BadValue("expected a float") from None
        else:
            raise _BadValue("expected a float")
        if math.isnan(number):
            raise _BadValue("expected a float, got NaN")
        return number
    if tp is str:
        if isinstance(value, str):
            return value
        raise _BadValue("expected a str")
    if isinstance(tp, type) and isinstance(value, tp):
        return value
    raise _BadValue(f"unsupported parameter type {type_name(tp)}")


def describe(config_cls: type) -> list[tuple[str, str, str, str]]:
    """(name, type, default, help) of each Config field, for listings and messages."""
    types_ = field_types(config_cls)
    rows = []
    for f in dataclasses.fields(config_cls):
        if not f.init:
            continue
        if f.default is not dataclasses.MISSING:
            default = _json_value(f.default)
        elif f.default_factory is not dataclasses.MISSING:
            default = _json_value(f.default_factory())
        else:
            default = "required"
        rows.append((f.name, type_name(types_[f.name]), repr(default) if default != "required"
                     else default, str(f.metadata.get("help", ""))))
    return rows


def _valid_keys(config_cls: type) -> str:
    rows = describe(config_cls)
    if not rows:
        return "this segmenter takes no parameters"
    return "valid: " + "; ".join(f"{n} ({t}, default {d})" for n, t, d, _ in rows)


def parse_param_args(args: Iterable[str]) -> dict[str, str]:
    """``["k=v", ...]`` -> ``{"k": "v"}``; malformed or repeated keys raise IvosError."""
    out: dict[str, str] = {}
    for arg in args:
        key, sep, value = arg.partition("=")
        key = key.strip()
        if not sep or not key:
            raise IvosError(f"--param {arg!r}: expected key=value")
        if key in out:
            raise IvosError(f"--param {key} given twice")
        out[key] = value
    return out


def build_config(config_cls: type, params: Mapping[str, Any] | None, segmenter: str = "") -> Any:
    """Validate ``params`` against ``config_cls`` and return the Config instance."""
    params = dict(params or {})
    who = f" for segmenter {segmenter}" if segmenter else ""
    types_ = field_types(config_cls)
    unknown = sorted(set(params) - set(types_))
    if unknown:
        raise IvosError(f"unknown parameter(s) {', '.join(unknown)}{who}; "
                        f"{_valid_keys(config_cls)}")
    values = {}
    for key, raw in params.items():
        try:
            values[key] = coerce(types_[key], raw)
        except _BadValue as exc:
            raise IvosError(f"parameter {key}={raw!r}{who}: {exc}; "
                            f"{_valid_keys(config_cls)}") from None
    try:
        return config_cls(**values)
    except (TypeError, ValueError) as exc:
        raise IvosError(f"invalid parameters{who}: {exc}; {_valid_keys(config_cls)}") from None


def _json_value(v: Any) -> Any:
    if isinstance(v, enum.Enum):
        return v.value if _plain(v.value) else v.name
    if isinstance(v, (tuple, list)):
        return [_json_value(x) for x in v]
    if isinstance(v, float) and math.isinf(v):
        return str(v)
    if v is None or _plain(v):
        return v
    return repr(v)


def config_to_json(config: Any) -> dict[str, Any]:
    """The full Config as JSON values (enums by value, tuples as lists); :func:`build_config`
    accepts the result back."""
    return {f.name: _json_value(getattr(config, f.name)) for f in dataclasses.fields(config)
            if f.init}
