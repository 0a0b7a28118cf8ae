"""Input errors and how their messages are worded, at the bottom of the package: every
layer that checks a scene (the loader, the grading, the planar test) raises
:class:`SceneError` without importing the loader, and the study reader
(:mod:`pipeline_fmu.sweep.study`) words its errors as the scene reader does."""
from __future__ import annotations

import difflib
import numbers
from pathlib import Path
from typing import Any


class Missing:
    """Sentinel for 'key not given' (shown as <missing> in error messages)."""

    def __repr__(self) -> str:
        return "<missing>"


MISSING: Any = Missing()


def type_name(value: object) -> str:
    """How an error message names the TOML type of a value ('a float', 'a table', ...)."""
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, numbers.Integral):
        return "an integer"
    if isinstance(value, numbers.Real):
        return "a float"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, (list, tuple)):
        return "an array"
    return type(value).__name__


def did_you_mean(word: str, options: tuple[str, ...] | list[str]) -> str:
    """The end of an 'unknown key' message: the closest allowed key, or all of them."""
    close = difflib.get_close_matches(word, list(options), n=1)
    if close:
        return f"; did you mean {close[0]!r}?"
    return f"; allowed: {', '.join(options)}"


MAX_SHOWN = 120  # characters of a bad value shown in a message


def short_repr(value: object) -> str:
    """``repr(value)``, cut to :data:`MAX_SHOWN` characters (a message names the value, it
    does not echo a megabyte of it); control characters come out escaped, as repr does."""
    try:
        text = repr(value)
    except RecursionError:  # a structure nested deeper than repr can walk
        text = f"<{type(value).__name__} nested too deeply to show>"
    if len(text) > MAX_SHOWN:
        text = text[:MAX_SHOWN - 20] + f"... ({len(text)} characters)"
    return text


class SceneError(ValueError):
    """A scene file is wrong. ``str(err)`` is the full user-facing message."""

    def __init__(self, file: str | Path | None, key: str, value: object, expected: str):
        self.file = str(file) if file is not None else "<scene>"
        self.key = key
        self.value = value
        self.expected = expected
        super().__init__(f"{self.file}: {key} = {short_repr(value)}: {expected}")


class TableError(ValueError):
    """A table file (CSV) is wrong. ``str(err)`` names the file, the row as the file counts
    it (:attr:`ROW` names it: "row", "line"), the column and what is wrong; ``row`` and
    ``column`` may be None for problems with the whole file."""

    UNNAMED = "<table>"  # the file's name in a message when it has none
    ROW = "row"

    def __init__(self, file: str | Path | None, row: int | None, column: str | None,
                 message: str):
        self.file = str(file) if file is not None else self.UNNAMED
        self.row = row
        self.column = column
        self.message = message
        where = [self.file]
        if row is not None:
            where.append(f"{self.ROW} {row}")
        if column is not None:
            where.append(f"column {column!r}")
        super().__init__(", ".join(where) + ": " + message)
