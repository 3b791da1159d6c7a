"""Text from users and files shown in the dashboard's Markdown, which viser renders as HTML."""

from __future__ import annotations

__all__ = ["md_text"]


def md_text(text: object) -> str:
    """``text`` as literal text inside viser Markdown (which renders HTML): every character that
    is not a letter, a digit or a space becomes a numeric character reference, so no tag, no
    entity, no Markdown syntax (emphasis, links, tables) can form. Control characters are dropped."""
    out = []
    for c in str(text):
        if c.isalnum() and c.isascii() or c == " ":
            out.append(c)
        elif c.isprintable():
            out.append(f"&#{ord(c)};")
    return "".join(out)
