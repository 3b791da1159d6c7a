"""Reading an untrusted TOML text: the prologue every input file shares.

Mission, weights, session, campaign-spec and calibration-target files all come through
:func:`parse_toml`, which refuses, each by an :class:`~core.errors.InputError` that names the file:

- a text over its size limit (counted before parsing), bytes that are not UTF-8, NUL bytes;
- invalid TOML (the parser's message, with its line and column);
- nesting deeper than :data:`MAX_DEPTH` arrays or tables. ``tomllib`` parses nested arrays by
  recursion, so a few thousand ``[`` raise ``RecursionError``; that is caught here and reported as
  nesting, and a shallower but still deep document is refused after parsing. No schema of ours
  nests deeper than 4.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

from core.errors import InputError

__all__ = ["parse_toml", "read_toml", "MAX_DEPTH"]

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
