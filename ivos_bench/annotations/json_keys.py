"""JSON parsing that finds duplicate object keys, with the line of every copy.

Python's ``json`` keeps the *last* value of a key that an object holds twice, silently:
a VIA 2 export with the same image key twice would lose the first copy's regions.
:func:`loads_checked` parses with an ``object_pairs_hook`` that only compares the pair
count with the dict size (C-level ``dict`` + ``len``; the cost is measured in
``benchmarks/results/via_read.md``), and only when that finds a duplicate does
:func:`find_duplicate_keys` scan the text once more for each duplicate's lines.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

#: The tokens that matter for key positions: strings and structural characters. Numbers,
#: ``true``/``false``/``null`` and whitespace contain none of these, so they are skipped.
_TOKEN = re.compile(r'"(?:[^"\\]|\\.)*"|[{}\[\],]')


@dataclass(frozen=True)
class DuplicateKey:
    """A key that an object holds more than once. ``path`` names the enclosing object
    (its keys from the top, array positions as ``[i]``; empty for the top object);
    ``first_line`` is the line of the first copy, ``line``/``column`` (1-based) where this
    later copy starts."""

    key: str
    path: tuple[str, ...]
    first_line: int
    line: int
    column: int

    def describe(self, lines: bool = True) -> str:
        """One line naming the key, where it is and (``lines``) both lines."""
        where = " > ".join(self.path) if self.path else "the top-level object"
        at = f" (lines {self.first_line} and {self.line})" if lines else ""
        return f"duplicate key {json.dumps(self.key)} in {where}{at}: JSON keeps only the last copy"


class _Obj:
    __slots__ = ("expect_key", "label", "seen")

    def __init__(self) -> None:
        self.seen: dict[str, int] = {}
        self.expect_key = True
        self.label = ""


class _Arr:
    __slots__ = ("index",)

    def __init__(self) -> None:
        self.index = 0


def find_duplicate_keys(text: str) -> list[DuplicateKey]:
    """Every later copy of a key within one JSON object of ``text``, in text order.

    ``text`` must be valid JSON (parse it first: this scanner does not check syntax). A key
    held three times gives two entries, each naming the first copy's line. Keys are compared
    decoded (``"a"`` and ``"\\u0061"`` are the same key), as ``json`` compares them."""
    out: list[DuplicateKey] = []
    stack: list[_Obj | _Arr] = []
    path: list[str] = []
    line, last = 1, 0
    for m in _TOKEN.finditer(text):
        tok = m.group()
        c = tok[0]
        top = stack[-1] if stack else None
        if c == '"':
            if isinstance(top, _Obj) and top.expect_key:
                pos = m.start()
                line += text.count("\n", last, pos)
                last = pos
                key = json.loads(tok)
                first = top.seen.get(key)
                if first is None:
                    top.seen[key] = line
                else:
                    out.append(DuplicateKey(key, tuple(path), first, line,
                                            pos - text.rfind("\n", 0, pos)))
                top.label = key
                top.expect_key = False
        elif c in "{[":
            if top is not None:
                path.append(top.label if isinstance(top, _Obj) else f"[{top.index}]")
            stack.append(_Obj() if c == "{" else _Arr())
        elif c in "}]":
            stack.pop()
            if stack:
                path.pop()
        elif isinstance(top, _Obj):  # ","
            top.expect_key = True
        elif top is not None:
            top.index += 1
    return out


def loads_checked(text: str) -> tuple[Any, list[DuplicateKey]]:
    """``json.loads(text)`` and the duplicate keys it met (empty: none; the common case
    costs one ``dict`` + ``len`` per object). Raises what ``json.loads`` raises
    (``json.JSONDecodeError``, ``RecursionError``). Where a key is duplicated the parsed
    object holds the last copy, as ``json.loads`` does: the caller decides."""
    found = False

    def pairs_hook(pairs: list[tuple[str, Any]], dict: type[dict[str, Any]] = dict,
                   len: Callable[[Any], int] = len) -> dict[str, Any]:
        # builtins bound as locals: this runs once per JSON object
        nonlocal found
        d = dict(pairs)
        if len(d) != len(pairs):
            found = True
        return d

    data = json.loads(text, object_pairs_hook=pairs_hook)
    return data, (find_duplicate_keys(text) if found else [])
