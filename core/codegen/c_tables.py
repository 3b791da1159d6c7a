"""The controller's tables as C text and their design hash: what an export writes
(core.codegen.export) and what a folder to be flown is checked against (core.codegen.folder).

- :func:`num`, :func:`array`, :func:`flag`: a double, a nested array, a boolean as C initializers that
  C reads back bit for bit (Python's shortest round-trip repr);
- :func:`tables_hash`: sha256 of the tables (sizes, coefficients, patterns, limits, C_er) and the layout
  version :data:`FORMAT`.
"""

from __future__ import annotations

import hashlib
import math

import numpy as np

from core.errors import InputError

__all__ = ["FORMAT", "num", "array", "flag", "tables_hash"]

#: the layout of the generated files (in the header as MRTRACK_FORMAT and in coefficients.json)
FORMAT = 1


def tables_hash(sizes, *, stacked, gz, omega, u_lo, u_hi, alpha, C_er, g, gm, om) -> str:
    """The design hash of the tables as arrays: what core.codegen.export.controller_hash hashes at export, and what
    core.codegen.folder recomputes from the C source of a folder to be flown."""
    d = hashlib.sha256(f"mrtrack-controller format {FORMAT}".encode())
    d.update(np.asarray(sizes, dtype="<i8").tobytes())
    for arr in (stacked, gz, omega, u_lo, u_hi, np.array(alpha, dtype=np.float64), C_er):
        d.update(np.ascontiguousarray(arr, dtype="<f8").tobytes())
    for arr in (g, gm, om):
        d.update(np.ascontiguousarray(arr, dtype=np.uint8).tobytes())
    return d.hexdigest()


def num(v: float) -> str:
    """A double as C reads it back bit for bit: Python's shortest round-trip repr."""
    v = float(v)
    if not math.isfinite(v):
        raise InputError(f"a non-finite value {v!r} cannot be written as a C constant")
    return repr(v)


def array(a, fmt=num, indent: int = 4, per_line: int = 4) -> str:
    """A C initializer for the nested array ``a`` (any number of dimensions)."""
    a = np.asarray(a)
    if a.ndim == 1:
        items = [fmt(v) for v in a.tolist()]
        if len(items) <= per_line:
            return "{" + ", ".join(items) + "}"
        pad = " " * indent
        rows = [", ".join(items[i:i + per_line]) for i in range(0, len(items), per_line)]
        return "{\n" + ",\n".join(pad + r for r in rows) + "\n" + " " * (indent - 4) + "}"
    pad = " " * indent
    inner = [pad + array(sub, fmt, indent + 4, per_line) for sub in a]
    return "{\n" + ",\n".join(inner) + "\n" + " " * (indent - 4) + "}"


def flag(v) -> str:
    return "1" if v else "0"
