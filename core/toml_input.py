"""Reading an untrusted TOML text: the one reader every input file goes through.

Mission, weights, session, campaign-spec and calibration-target files all come through
:func:`parse_toml`, which refuses, each by an :class:`~core.errors.InputError` that names the file:

- a text over its size limit (counted before parsing), bytes that are not UTF-8, NUL bytes;
- invalid TOML (the parser's message, with its line and column);
- nesting deeper than :data:`MAX_DEPTH` arrays or tables. ``tomllib`` parses nested arrays by
  recursion, so a few thousand ``[`` raise ``RecursionError``; that is caught here and reported as
  nesting, and a shallower but still deep document is refused after parsing. No schema of ours
  nests deeper than 4.

Then each table of a file is checked against its kind's field table (a mapping of key to
:class:`Field`, declared next to the parser of that kind) by :func:`check_table`: an unknown key
is named with the closest valid one, a required key that is missing is named, and every value
must be of its field's kind. What a value means (ranges, units, counts) stays with the parser.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from core.errors import InputError, did_you_mean, fmt

__all__ = ["parse_toml", "read_toml", "check_table", "Field", "KINDS", "MAX_DEPTH"]

#: the deepest nesting of tables and arrays any input file may have
MAX_DEPTH = 8


def _deeper_than(value, limit: int) -> bool:
    """True when tables and arrays nest more than ``limit`` levels (the document itself is level 1);
    iterative, so a deep value cannot recurse here either."""
    stack = [(value, 1)]
    while stack:
        v, level = stack.pop()
        if isinstance(v, (dict, list)):
            if level > limit:
                return True
            stack.extend((c, level + 1) for c in (v.values() if isinstance(v, dict) else v))
    return False


def parse_toml(text: str | bytes, what: str, max_chars: int) -> dict:
    """``text`` parsed as TOML; ``what`` names the input in every error ("mission file m.toml")."""
    if isinstance(text, (bytes, bytearray)):
        if len(text) > max_chars:
            raise InputError(f"{what}: {len(text)} bytes exceed the limit of {max_chars}")
        try:
            text = bytes(text).decode("utf-8")
        except UnicodeDecodeError:
            raise InputError(f"{what} is not UTF-8 text (a binary file?)") from None
    if len(text) > max_chars:
        raise InputError(f"{what}: {len(text)} characters exceed the limit of {max_chars}")
    if "\x00" in text:
        raise InputError(f"{what}: holds NUL bytes: it is not a TOML text file")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{what}: not valid TOML: {exc}") from None
    except RecursionError:
        raise InputError(f"{what}: arrays or tables nested deeper than the limit of {MAX_DEPTH}") from None
    if _deeper_than(data, MAX_DEPTH):
        raise InputError(f"{what}: arrays or tables nested deeper than the limit of {MAX_DEPTH}")
    return data


def read_toml(path: str | Path, what: str, max_bytes: int) -> dict:
    """The file at ``path`` (a regular file of at most ``max_bytes``) parsed by :func:`parse_toml`."""
    p = Path(path)
    try:
        if not p.is_file():
            raise InputError(f"{what}: not a readable file")
        if p.stat().st_size > max_bytes:
            raise InputError(f"{what}: {p.stat().st_size} bytes exceed the limit of {max_bytes}")
        raw = p.read_bytes()
    except OSError as exc:
        raise InputError(f"{what}: cannot be read ({exc.strerror or exc})") from None
    return parse_toml(raw, what, max_bytes)


def _real(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


#: the kinds a field may have: (test, what the error says a value must be)
KINDS: dict[str, tuple[Any, str]] = {
    "number": (lambda v: _real(v) and math.isfinite(v), "a number"),
    "numbers": (lambda v: ((_real(v) and math.isfinite(v)) or (isinstance(v, list) and bool(v) and all(_real(x) for x in v))),
                "a number or an array of numbers"),
    "number list": (lambda v: isinstance(v, list) and all(_real(x) for x in v), "an array of numbers"),
    "integer": (lambda v: isinstance(v, int) and not isinstance(v, bool), "a whole number"),
    "string": (lambda v: isinstance(v, str), "a string"),
    "bool": (lambda v: isinstance(v, bool), "true or false"),
    "table": (lambda v: isinstance(v, dict), "a table"),
    "tables": (lambda v: isinstance(v, list) and all(isinstance(x, dict) for x in v), "an array of tables"),
    "any": (lambda v: True, "anything"),
}


@dataclass(frozen=True)
class Field:
    """One key of a TOML table: the kind of its value (:data:`KINDS`) and whether the table must have it."""

    kind: str = "any"
    required: bool = False

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"Field kind {self.kind!r} is not one of {', '.join(KINDS)}")


def check_table(table: Any, fields: Mapping[str, Field], what: str, where: str = "") -> dict:
    """``table`` checked against its field table, then returned as it is.

    InputError, in this order: ``table`` is not a table; a key not in ``fields`` (with the closest
    valid one); a required key missing; a value not of its field's kind (a number that is not
    finite says so). Every message starts with ``what`` (the file) and then ``where`` (the table
    inside it, e.g. "segment 2: " or "[sensors] "), so that it names the entry to fix.
    """
    if not isinstance(table, dict):
        raise InputError(f"{what}: {where}{fmt(table)} must be a table")
    for key in table:
        if key not in fields:
            raise InputError(f"{what}: {where}unknown key {key!r}: {did_you_mean(str(key), fields)}")
    for key, field in fields.items():
        if key not in table:
            if field.required:
                raise InputError(f"{what}: {where}lacks {key!r}")
            continue
        value = table[key]
        ok, must = KINDS[field.kind]
        if not ok(value):
            finite = field.kind in ("number", "numbers") and _real(value) and not math.isfinite(value)
            raise InputError(f"{what}: {where}{key} = {fmt(value)} must be {'a finite number' if finite else must}")
    return table
