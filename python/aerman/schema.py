"""The reader shared by every TOML file of aerman (model files, gains files).

A :class:`Reader` checks the shape and type of what ``tomllib`` returned:
tables with their known and required keys, finite numbers, strings,
vectors, matrices and arrays of tables.  Every refusal is raised as the
caller's error type with the message ``"<file>: <field>: <what is wrong>"``,
the field written as a schema path (``arm.links[1].inertia[2][0]``).
:func:`read_toml` reads and parses a file with the same naming, including
the field a TOML syntax error points at.

Only types and shapes are checked here; what a value means (a positive mass,
a certified gain) is checked by the code that owns the meaning.
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["Reader", "field_at_error", "join", "read_toml"]


def join(prefix: str, key: str) -> str:
    """The schema path of ``key`` inside the table at ``prefix``."""
    return f"{prefix}.{key}" if prefix else key


class Reader:
    """Type and shape checks of parsed TOML, naming ``source`` and the field.

    ``error`` is the exception type raised (it takes one message argument).
    """

    def __init__(self, source: str, error: type[Exception]):
        self.source = source
        self.error = error

    def fail(self, field: str, msg: str) -> Exception:
        """The error for ``field`` (the caller raises it)."""
        return self.error(f"{self.source}: {field or '(top level)'}: {msg}")

    def table(self, value: Any, field: str, keys: Mapping[str, bool]) -> Mapping[str, Any]:
        """A table whose keys are all in ``keys`` (name → required)."""
        if not isinstance(value, Mapping):
            raise self.fail(field, f"expected a table, got {type(value).__name__}")
        for k in value:
            if k not in keys:
                allowed = ", ".join(sorted(keys))
                raise self.fail(join(field, k), f"unknown key (allowed: {allowed})")
        for k, required in keys.items():
            if required and k not in value:
                raise self.fail(join(field, k), "missing required field")
        return value

    def number(
        self, value: Any, field: str, *, positive: bool = False, nonneg: bool = False
    ) -> float:
        """A finite number (an integer or a float, not a bool), optionally > 0 or ≥ 0."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(field, f"expected a number, got {type(value).__name__}")
        x = float(value)
        if not math.isfinite(x):
            raise self.fail(field, f"must be finite, got {value!r}")
        if positive and not x > 0.0:
            raise self.fail(field, f"must be > 0, got {value!r}")
        if nonneg and x < 0.0:
            raise self.fail(field, f"must be ≥ 0, got {value!r}")
        return x

    def integer(self, value: Any, field: str) -> int:
        """An integer (not a bool)."""
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(field, f"expected an integer, got {type(value).__name__}")
        return value

    def string(self, value: Any, field: str, choices: tuple[str, ...] | None = None) -> str:
        """A string, optionally one of ``choices``."""
        if not isinstance(value, str):
            raise self.fail(field, f"expected a string, got {type(value).__name__}")
        if choices is not None and value not in choices:
            raise self.fail(field, f"expected one of {', '.join(choices)}, got {value!r}")
        return value

    def array(
        self,
        value: Any,
        field: str,
        *,
        min_len: int = 0,
        max_len: int | None = None,
        what: str = "values",
    ) -> list[Any]:
        """An array of min_len..max_len elements (their types are the caller's)."""
        n = len(value) if isinstance(value, list) else None
        if n is None or n < min_len or (max_len is not None and n > max_len):
            want = f"{min_len} to {max_len}" if max_len is not None else f"at least {min_len}"
            got = f"{n} elements" if n is not None else type(value).__name__
            raise self.fail(field, f"expected an array of {want} {what}, got {got}")
        return list(value)

    def strings(self, value: Any, field: str) -> list[str]:
        """An array of strings."""
        return [
            self.string(v, f"{field}[{i}]")
            for i, v in enumerate(self.array(value, field, what="strings"))
        ]

    def vector(self, value: Any, field: str, n: int | None = None) -> list[float]:
        """An array of ``n`` finite numbers (any length if ``n`` is None)."""
        if not isinstance(value, list) or (n is not None and len(value) != n):
            got = f"length {len(value)}" if isinstance(value, list) else type(value).__name__
            raise self.fail(
                field, f"expected an array of {n if n is not None else 'some'} numbers, got {got}"
            )
        return [self.number(v, f"{field}[{i}]") for i, v in enumerate(value)]

    def matrix(self, value: Any, field: str, shape: tuple[int, int]) -> npt.NDArray[np.float64]:
        """An array of ``shape[0]`` rows of ``shape[1]`` finite numbers."""
        if not isinstance(value, list) or len(value) != shape[0]:
            got = f"{len(value)} rows" if isinstance(value, list) else type(value).__name__
            raise self.fail(field, f"expected {shape[0]} rows of {shape[1]} numbers, got {got}")
        rows = [self.vector(r, f"{field}[{i}]", shape[1]) for i, r in enumerate(value)]
        return np.array(rows, dtype=float).reshape(shape)


_KEY_LINE = re.compile(r"^\s*([A-Za-z0-9_\-]+)\s*=")
_TABLE_LINE = re.compile(r"^\s*(\[\[?)\s*([A-Za-z0-9_.\-]+)\s*\]\]?")
_AT_LINE = re.compile(r"at line (\d+)")


def field_at_error(text: str, message: str) -> str:
    """The schema path (``arm.links[1].inertia``) of the key on the line a
    TOML syntax error points at (the last key for "end of document")."""
    lines = text.splitlines()
    m = _AT_LINE.search(message)
    upto = int(m.group(1)) if m else len(lines)
    table, field = "", ""
    counts: dict[str, int] = {}
    for line in lines[:upto]:
        code = line.split("#", 1)[0]
        t = _TABLE_LINE.match(code)
        if t:
            name = t.group(2)
            if t.group(1) == "[[":
                counts[name] = counts.get(name, -1) + 1
                table = f"{name}[{counts[name]}]"
            else:
                table = name
            field = table
            continue
        k = _KEY_LINE.match(code)
        if k:
            field = join(table, k.group(1))
    return field


def read_toml(
    path: str | Path, error: type[Exception], what: str = "file"
) -> tuple[dict[str, Any], bytes]:
    """Read and parse a TOML file: (its data, its bytes).

    Raises ``error`` naming the file for a file that cannot be read, is not
    UTF-8 (with the byte offset) or is not TOML (with the field at the error).
    """
    p = Path(path)
    try:
        raw = p.read_bytes()
    except OSError as e:
        raise error(f"{p}: cannot read {what}: {e.strerror or e}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise error(f"{p}: not UTF-8 text ({e.reason} at byte {e.start})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        where = field_at_error(text, str(e))
        where = f"{where}: " if where else ""
        raise error(f"{p}: {where}invalid TOML (truncated or damaged file?): {e}") from None
    return data, raw
