"""Reading the project's small JSON files (session.json, split files, run.json, ...) with
located errors: one place for the read, decode and "must be an object" checks."""

from __future__ import annotations

import json
from typing import Any

from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.storage import AnyPath, as_path


def read_json_object(path: str | AnyPath) -> dict[str, Any]:
    """The JSON object in ``path``. Unreadable file or invalid JSON: InputUnreadable naming
    the file (and line, column); valid JSON that is not an object: IvosError."""
    return read_json_object_bytes(path)[0]


def read_json_object_bytes(path: str | AnyPath) -> tuple[dict[str, Any], bytes]:
    """:func:`read_json_object` and the file's bytes (for a caller that also hashes them)."""
    path = as_path(path)
    try:
        raw = path.read_bytes()
        text = raw.decode("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else exc
        raise InputUnreadable(f"cannot read: {reason}", file=path) from exc
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputUnreadable(f"not valid JSON: {exc.msg}", file=path, line=exc.lineno,
                              column=exc.colno) from exc
    if not isinstance(data, dict):
        raise IvosError("must hold a JSON object", file=path)
    return data, raw
