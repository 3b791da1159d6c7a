"""The compiler of the hot path: numba's ``njit(cache=True)`` with the cache in the user's cache folder.

The truth model, the RK4 step, the sensor sampling and the Eq. 23 controller step are plain
scalar code compiled to machine code by numba (``nopython`` mode, no fast-math: IEEE
arithmetic as in CPython, so results do not depend on whether a function runs compiled).

Cache. Compiled code is cached on disk (numba's ``cache=True``) under
``$MRTRACK_CACHE/numba/<fingerprint>`` (default ``~/.cache/mrtrack``; seeded from
``$MRTRACK_CACHE_SEED`` where an image ships one, core.cache_dir), never next to the
sources: an installed package may be read-only, and a cache inside it would outlive an
upgrade. The fingerprint hashes every ``core`` source file, numba's and Python's version.
Why: numba checks only the timestamp of the file that *defines* a cached function, not of
the files that define the functions it calls (inlined into its machine code), nor of the
module constants it froze at compile time (the parameter layout of
core.rotorcraft.params). A change anywhere in ``core`` therefore gets a fresh folder.

Inside that folder the files are named by module (``rotorcraft/model``), not by the absolute
path of the sources as numba's own locator does: a checkout and an installed copy of the same
sources (the same fingerprint) share one cache. numba still checks each file's content hash.

Weak points: a cold start compiles every kernel (about 13 s on a quiet 2-core machine, measured
in benchmarks/bench_design_simulate.py); folders of older fingerprints are left behind (delete
``$MRTRACK_CACHE/numba`` freely); the module-named locator uses numba's locator classes (private
API, numba 0.68): should they change, numba's own path-keyed locator in the same folder is used.
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

__all__ = ["jit", "cache_folder", "call_c_step"]


_ROOT = Path(__file__).resolve().parent


def _fingerprint() -> str:
    import numba

    root = _ROOT
    digest = hashlib.sha256(f"numba {numba.__version__} python {sys.version}".encode())
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _folder() -> Path:
    from core.cache_dir import cache_root

    return cache_root() / "numba" / _fingerprint()


def cache_folder() -> Path:
    """The folder numba's cache files go to (see the module docstring), fixed when core.jit was imported:
    the sources edited afterwards do not move it."""
    return _FOLDER


def _module_locator(folder: str):
    """A numba cache locator for the functions of ``core``: ``folder``/<package path of the module>."""
    from numba.core import caching

    class ModuleLocator(caching._SourceFileBackedLocatorMixin, caching._CacheLocator):
        def __init__(self, py_func, py_file):
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            rel = Path(py_file).resolve().relative_to(_ROOT).parent.as_posix()
            self._cache_path = os.path.join(folder, "core" if rel == "." else rel)

        def get_cache_path(self):
            return self._cache_path

        @classmethod
        def from_function(cls, py_func, py_file):
            try:
                Path(py_file).resolve().relative_to(_ROOT)
            except (ValueError, OSError):
                return None  # not ours: numba's own locators
            return super().from_function(py_func, py_file)

    impl = getattr(caching, "CacheImpl", None) or caching._CacheImpl  # type: ignore[attr-defined]  # older numba
    if ModuleLocator not in impl._locator_classes:
        impl._locator_classes = [ModuleLocator, *impl._locator_classes]


def _configure():
    folder = str(_FOLDER)
    os.environ["NUMBA_CACHE_DIR"] = folder  # read when numba is first imported ...
    import numba
    from numba.core import config

    config.CACHE_DIR = folder  # ... and here in case it was imported before us
    try:
        _module_locator(folder)
    except (AttributeError, TypeError):  # numba's private locator API changed: its path-keyed default
        pass
    return numba


_FOLDER = _folder()
_numba = _configure()


def jit(fn):
    """``numba.njit(cache=True, nogil=True)``: compiled on first call (or loaded from the cache folder);
    the compiled code releases the GIL, so flights on threads run in parallel (core.flight.simulate.simulate_many)."""
    return _numba.njit(cache=True, nogil=True)(fn)


def _call_c_step():
    """The intrinsic :data:`call_c_step` (built after numba is configured above)."""
    from llvmlite import ir
    from numba.core import types
    from numba.extending import intrinsic

    @intrinsic
    def call_c_step(typingctx, fn, state, y, fresh, ref, out):
        """``int fn(void *state, const double *y, const unsigned char *fresh, const double *ref, double *out)``
        called from compiled code: ``fn`` the function's address (an integer, from ctypes), the other
        arguments contiguous arrays passed by their data pointers. Used by core.flight.loop.fly to step an
        exported C controller (core.codegen.build) inside the compiled loop; the address is data, so
        the compiled loop is cached like any other."""
        if not isinstance(fn, types.Integer) or not all(isinstance(a, types.Array) for a in (state, y, fresh, ref, out)):
            return None
        sig = types.int32(fn, state, y, fresh, ref, out)

        def codegen(context, builder, signature, args):
            i8p = ir.IntType(8).as_pointer()
            ptrs = [builder.bitcast(context.make_array(ty)(context, builder, val).data, i8p)
                    for ty, val in zip(signature.args[1:], args[1:])]
            fnty = ir.FunctionType(ir.IntType(32), [i8p] * 5)
            return builder.call(builder.inttoptr(args[0], fnty.as_pointer()), ptrs)

        return sig, codegen

    return call_c_step


call_c_step = _call_c_step()
