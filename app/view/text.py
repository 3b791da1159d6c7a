"""Text shown in the dashboard's Markdown (which viser renders as HTML): text from users and files made
literal, and the words that say whether a number was flown with sensor noise."""

from __future__ import annotations

__all__ = ["md_text", "noise_state"]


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


def noise_state(noise: bool, seeds: int | None = None, seed: int | None = None) -> str:
    """Whether the numbers beside it were flown with sensor noise: "noise-free", or "with sensor noise"
    and the seeds (``seeds``: how many flights, one seed each; ``seed``: the one seed of a single flight).
    The first view flies noise-free by default, the GPS-period study and the Monte Carlo always with noise:
    every place that shows such a number says which."""
    if not noise:
        return "noise-free"
    if seeds is not None:
        return f"with sensor noise, {int(seeds)} seed{'' if int(seeds) == 1 else 's'}"
    return "with sensor noise" + ("" if seed is None else f", seed {int(seed)}")
