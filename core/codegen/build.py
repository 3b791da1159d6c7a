"""Compiling an exported controller with the system C compiler, and loading it for the simulator.

:func:`check_compiles` compiles an export folder with the strict flags the export promises
(:data:`STRICT_FLAGS`) into an object file and returns its size. :func:`build_shared` compiles it,
with the simulator's shim (core.codegen.c_source.SHIM), into a shared library cached by content
hash under ``$MRTRACK_CACHE/controllers/`` (core.cache_dir): the hash covers the two exported C
files, the shim, the flags and the compiler's identity, so an edited export or another compiler
builds afresh, and a repeated flight loads the library it built before. The write is atomic (a
temporary file renamed), so processes building together never load half a library.

:class:`CController` loads the library with ctypes. core.flight.simulate.simulate(controller=...) flies
it: core.flight.loop.fly calls its step through the function pointer :attr:`CController.step_address`
(core.jit.call_c_step), inside the compiled loop.

The compiler is ``$CC`` when set, else ``cc``; none found is an InputError naming it.
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from core.codegen import c_source
from core.codegen.export import FORMAT
from core.errors import InputError

__all__ = ["STRICT_FLAGS", "BUILD_FLAGS", "find_compiler", "check_compiles", "build_shared", "CController"]

#: the flags the generated C must compile cleanly with (the export's promise; tests hold it)
STRICT_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wshadow", "-Wconversion", "-O2")
#: the simulator's shared library: the strict flags, position-independent, no fused multiply-adds
BUILD_FLAGS = STRICT_FLAGS + ("-ffp-contract=off", "-fPIC", "-shared")
#: a compile taking longer than this is stopped (the paper's export compiles in a few seconds)
COMPILE_TIMEOUT_S = 600


def find_compiler() -> str:
    """The C compiler's path: ``$CC`` (a name on PATH or a path) or ``cc``; InputError when there is none."""
    name = os.environ.get("CC", "").strip() or "cc"
    found = shutil.which(name)
    if not found:
        raise InputError(f"no C compiler found: {name!r} is not on PATH (install one, e.g. gcc, or set CC)")
    return found


@functools.lru_cache(maxsize=8)
def _identity(cc: str) -> str:
    try:
        out = subprocess.run([cc, "--version"], capture_output=True, text=True, timeout=60)
        return cc + "\n" + (out.stdout or out.stderr)
    except (OSError, subprocess.SubprocessError) as exc:
        raise InputError(f"the C compiler {cc} does not run ({exc})") from None


def _sources(folder: str | Path) -> tuple[Path, Path]:
    p = Path(folder)
    h, c = p / "mrtrack_controller.h", p / "mrtrack_controller.c"
    if not p.is_dir():
        raise InputError(f"{p} is not a folder holding an exported controller")
    for f in (h, c):
        if not f.is_file():
            raise InputError(f"{p} lacks {f.name}: export the controller with mrtrack export-controller")
    return h, c


def _compile(cc: str, args: list[str], what: str) -> None:
    try:
        out = subprocess.run([cc, *args], capture_output=True, text=True, timeout=COMPILE_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        raise InputError(f"compiling {what} took longer than {COMPILE_TIMEOUT_S} s") from None
    except OSError as exc:
        raise InputError(f"the C compiler {cc} does not run ({exc.strerror or exc})") from None
    if out.returncode != 0:
        lines = [ln for ln in (out.stderr or out.stdout).splitlines() if "error" in ln] or (out.stderr or "").splitlines()
        first = lines[0].strip() if lines else f"exit status {out.returncode}"
        raise InputError(f"compiling {what} failed: {first[:300]}")


def check_compiles(folder: str | Path, flags: tuple[str, ...] = STRICT_FLAGS) -> int:
    """Compile the export in ``folder`` to an object file with ``flags`` (default the strict set);
    returns the object's size in bytes. InputError with the compiler's first error line otherwise."""
    _h, c = _sources(folder)
    cc = find_compiler()
    with tempfile.TemporaryDirectory(prefix="mrtrack-cc-") as tmp:
        obj = Path(tmp) / "mrtrack_controller.o"
        _compile(cc, [*flags, "-c", str(c), "-o", str(obj)], str(c))
        return obj.stat().st_size


def build_shared(folder: str | Path) -> Path:
    """The shared library of the export in ``folder`` with the simulator's shim, compiled once per
    content hash into ``$MRTRACK_CACHE/controllers/`` (module docstring)."""
    from core.cache_dir import cache_root

    h, c = _sources(folder)
    cc = find_compiler()
    digest = hashlib.sha256()
    for part in (h.read_bytes(), c.read_bytes(), c_source.SHIM.encode(), " ".join(BUILD_FLAGS).encode(),
                 _identity(cc).encode()):
        digest.update(hashlib.sha256(part).digest())
    root = cache_root() / "controllers"
    lib = root / f"mrtrack-{digest.hexdigest()[:24]}.so"
    if lib.is_file():
        return lib
    root.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="mrtrack-cc-") as tmp:
        shim = Path(tmp) / "mrtrack_sim_shim.c"
        shim.write_text(c_source.SHIM)
        fd, out = tempfile.mkstemp(dir=root, prefix=f".{lib.name}.", suffix=".tmp")
        os.close(fd)
        try:
            _compile(cc, [*BUILD_FLAGS, "-I", str(h.parent), str(c), str(shim), "-o", out, "-lm"], str(c))
            os.replace(out, lib)
        finally:
            if os.path.exists(out):
                os.unlink(out)
    return lib


class CController:
    """An exported controller compiled and loaded (ctypes) for the simulator.

    ``sizes`` = (nK, nYM, nE, nU, h); ``base_period``, ``position_period`` [s]; ``design_hash`` the header's MRTRACK_DESIGN_HASH;
    ``state_bytes`` sizeof(mrtrack_state); ``step_state_address`` / ``step_error_address`` the
    addresses of the shim's steps from the measured state and from error coordinates, which
    core.flight.loop.fly calls; :meth:`step` calls the same from Python (tests, benchmarks)."""

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        self.library = build_shared(folder)
        lib = ctypes.CDLL(str(self.library))
        self._lib = lib
        lib.mrtrack_sim_state_size.restype = ctypes.c_size_t
        lib.mrtrack_sim_state_size.argtypes = []
        lib.mrtrack_sim_design_hash.restype = ctypes.c_char_p
        lib.mrtrack_sim_design_hash.argtypes = []
        sizes = (ctypes.c_int * 6)()
        lib.mrtrack_sim_sizes.argtypes = [ctypes.c_void_p]
        lib.mrtrack_sim_sizes(sizes)
        if sizes[5] != FORMAT:
            raise InputError(f"{self.folder}: the export is of format {sizes[5]}, this version reads {FORMAT}: "
                             "export again")
        self.sizes = tuple(int(v) for v in sizes[:5])
        periods = (ctypes.c_double * 2)()
        lib.mrtrack_sim_periods.argtypes = [ctypes.c_void_p]
        lib.mrtrack_sim_periods.restype = None
        lib.mrtrack_sim_periods(periods)
        self.base_period, self.position_period = float(periods[0]), float(periods[1])
        self.design_hash = lib.mrtrack_sim_design_hash().decode()
        self.state_bytes = int(lib.mrtrack_sim_state_size())
        vp = ctypes.c_void_p
        lib.mrtrack_sim_init.argtypes = [vp, vp]
        lib.mrtrack_sim_init.restype = None
        for name in ("mrtrack_sim_step_state", "mrtrack_sim_step_error"):
            fn = getattr(lib, name)
            fn.argtypes = [vp] * 5
            fn.restype = ctypes.c_int
        self.step_state_address = ctypes.cast(lib.mrtrack_sim_step_state, vp).value
        self.step_error_address = ctypes.cast(lib.mrtrack_sim_step_error, vp).value

    def new_state(self, u_trim) -> np.ndarray:
        """A fresh mrtrack_state (bytes, 16-byte aligned by numpy), initialized at ``u_trim`` [rad]."""
        state = np.zeros(self.state_bytes + 16, dtype=np.uint8)
        off = (-state.ctypes.data) % 16
        state = state[off:off + self.state_bytes]
        u = np.ascontiguousarray(u_trim, dtype=np.float64)
        if u.shape != (self.sizes[3],):
            raise InputError(f"the trim input has {u.size} entries, the controller takes {self.sizes[3]}")
        self._lib.mrtrack_sim_init(state.ctypes.data, u.ctypes.data)
        return state

    def step(self, state: np.ndarray, y, fresh, ref12, raw: bool = False) -> tuple[int, np.ndarray, float]:
        """One tick through ctypes: ``y`` the measured state (``raw``) or error coordinates, ``fresh``
        (nYM,) flags, ``ref12`` = [p_C, lambda_C, v_C, omega_C]; returns (status, u, alpha)."""
        y = np.ascontiguousarray(y, dtype=np.float64)
        f = np.ascontiguousarray(fresh, dtype=np.uint8)
        r = np.ascontiguousarray(ref12, dtype=np.float64)
        out = np.empty(self.sizes[3] + 1)
        fn = self._lib.mrtrack_sim_step_state if raw else self._lib.mrtrack_sim_step_error
        status = fn(state.ctypes.data, y.ctypes.data, f.ctypes.data, r.ctypes.data, out.ctypes.data)
        return int(status), out[:-1].copy(), float(out[-1])
