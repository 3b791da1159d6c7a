"""Text from untrusted places (result tables, uploaded names) made safe to print and to draw.

- :func:`printable`: control and format characters removed (terminal escapes such as ESC ``[2J``,
  carriage returns, bidirectional overrides), shortened to a limit: what a terminal or a report
  shows of a string from a file.
- :func:`plain_title`: the same, with matplotlib's math delimiter ``$`` escaped, so that a name
  such as ``$\\frac{1}{$`` is drawn as written instead of failing the figure.
"""

from __future__ import annotations

import unicodedata

__all__ = ["printable", "plain_title"]


def printable(value: object, limit: int = 200) -> str:
    """``str(value)`` without characters of Unicode category C (controls, format, unassigned), at most
    ``limit`` characters ("..." marks a cut)."""
    text = "".join(c if unicodedata.category(c)[0] != "C" else "" for c in str(value))
    return text if len(text) <= limit else text[: limit - 3] + "..."


def plain_title(value: object, limit: int = 200) -> str:
    """:func:`printable`, with ``$`` escaped for matplotlib (no mathtext from a user's string)."""
    return printable(value, limit).replace("$", r"\$")
