"""A progress bar on stderr for the long computations of the command line (design_family's progress callback)."""

from __future__ import annotations

import sys
from typing import Callable

__all__ = ["terminal_progress"]


def terminal_progress(label: str = "design family") -> Callable[[float, str], None]:
    """A progress bar on stderr for design_family's progress callback."""

    def show(frac: float, text: str) -> None:
        n = int(round(30 * frac))
        sys.stderr.write(f"\r{label} [{'#' * n}{'.' * (30 - n)}] {100 * frac:5.1f}%  {text[:50]:<50}")
        if frac >= 1.0:
            sys.stderr.write("\n")
        sys.stderr.flush()

    return show
