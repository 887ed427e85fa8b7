"""The project's one error type: a clear, located message for the user.

Every failure a user can cause (bad files, bad options, bad data) is raised as
:class:`IvosError` (or a subclass). The CLI prints ``str(error)`` as one line and
exits non-zero; only ``--debug`` shows a traceback.
"""

from __future__ import annotations

import os
from dataclasses import dataclass


@dataclass(frozen=True)
class Location:
    """Where a problem is: a file and, where they apply, line/column, frame and region."""

    file: str | None = None
    line: int | None = None
    column: int | None = None
    frame: str | int | None = None
    region: int | str | None = None

    def __str__(self) -> str:
        parts: list[str] = []
        if self.file is not None:
            where = self.file
            if self.line is not None:
                where += f":{self.line}"
                if self.column is not None:
                    where += f":{self.column}"
            parts.append(where)
        if self.frame is not None:
            parts.append(f"frame {self.frame}")
        if self.region is not None:
            parts.append(f"region {self.region}")
        return ", ".join(parts)


class IvosError(Exception):
    """A user-facing error. ``str()`` is one line: ``<location>: <what is wrong>``."""

    exit_code: int = 1

    def __init__(self, message: str, location: Location | None = None, *,
                 file: str | os.PathLike[str] | object | None = None, line: int | None = None,
                 column: int | None = None, frame: str | int | None = None,
                 region: int | str | None = None) -> None:
        if location is None and any(v is not None for v in (file, line, column, frame, region)):
            location = Location(None if file is None else str(file), line, column, frame, region)
        self.message = message
        self.location = location
        super().__init__(self.__str__())

    def __str__(self) -> str:
        where = str(self.location) if self.location is not None else ""
        return f"{where}: {self.message}" if where else self.message


class InputUnreadable(IvosError):
    """The input cannot be read at all (missing file, not JSON/CSV, unknown format)."""

    exit_code = 2
