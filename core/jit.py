"""The compiler of the hot path: numba's ``njit(cache=True)`` with the cache in the user's cache folder.

The truth model, the RK4 step, the sensor sampling and the Eq. 23 controller step are plain
scalar code compiled to machine code by numba (``nopython`` mode, no fast-math: IEEE
arithmetic as in CPython, so results do not depend on whether a function runs compiled).

Cache. Compiled code is cached on disk (numba's ``cache=True``) under
``$MRTRACK_CACHE/numba/<fingerprint>`` (default ``~/.cache/mrtrack``), never next to the
sources: an installed package may be read-only, and a cache inside it would outlive an
upgrade. The fingerprint hashes every ``core`` source file, numba's and Python's version.
Why: numba checks only the timestamp of the file that *defines* a cached function, not of
the files that define the functions it calls (inlined into its machine code), nor of the
module constants it froze at compile time (the parameter layout of
core.rotorcraft.params). A change anywhere in ``core`` therefore gets a fresh folder.

Weak points: a cold start compiles every kernel (several seconds, measured in
benchmarks/bench_design_simulate.py); folders of older fingerprints are left behind
(delete ``$MRTRACK_CACHE/numba`` freely).
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

__all__ = ["jit", "cache_folder"]


def _fingerprint() -> str:
    import numba

    root = Path(__file__).resolve().parent
    digest = hashlib.sha256(f"numba {numba.__version__} python {sys.version}".encode())
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def cache_folder() -> Path:
    """The folder numba's cache files go to (see the module docstring)."""
    base = Path(os.environ.get("MRTRACK_CACHE", Path.home() / ".cache" / "mrtrack"))
    return base / "numba" / _fingerprint()


def _configure():
    folder = str(cache_folder())
    os.environ["NUMBA_CACHE_DIR"] = folder  # read when numba is first imported ...
    import numba
    from numba.core import config

    config.CACHE_DIR = folder  # ... and here in case it was imported before us
    return numba


_numba = _configure()


def jit(fn):
    """``numba.njit(cache=True, nogil=True)``: compiled on first call (or loaded from the cache folder);
    the compiled code releases the GIL, so flights on threads run in parallel (core.simulate.simulate_many)."""
    return _numba.njit(cache=True, nogil=True)(fn)
