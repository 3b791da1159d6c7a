"""Compiling an exported controller with the system C compiler, and loading it for the simulator.

Only the two generated C files reach the compiler. :func:`private_copy` writes the bytes that
core.codegen.folder.read_sources read and checked (size limits, regular files only, the directives
checked, the design hash recomputed from the tables), with the simulator's shim, into a new private
folder (``mkdtemp``, mode 0700); the compiler runs there, with no ``-I`` at all (the quoted
``#include "mrtrack_controller.h"`` finds the copy beside the including file), that folder as its
working folder, and an environment without the variables that add include or library folders
(:data:`KEPT_ENV`). No other file of the export folder can be included: a planted ``stddef.h`` is
never seen.

:func:`check_compiles` compiles an export folder with the strict flags the export promises
(:data:`STRICT_FLAGS`) into an object file and returns its size. :func:`build_shared` compiles it,
with the shim, into a shared library cached under ``$MRTRACK_CACHE/controllers/`` (core.cache_dir)
by :func:`build_key`: the sha256 of every input of the compile, i.e. the name and exact bytes of each
file copied, the flags, the environment given to the compiler and the compiler's identity (its path,
resolved path, size, modification time and ``--version``), so an edited export, another shim or
another compiler builds afresh, and a repeated flight loads the library it built before. The write
is atomic (a temporary file renamed), so processes building together never load half a library.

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
from core.codegen.folder import HEADER, SOURCE, Sources, read_sources
from core.errors import InputError

__all__ = ["STRICT_FLAGS", "BUILD_FLAGS", "KEPT_ENV", "find_compiler", "private_copy", "build_key", "check_compiles",
           "build_shared", "CController"]

#: the flags the generated C must compile cleanly with (the export's promise; tests hold it)
STRICT_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wshadow", "-Wconversion", "-O2")
#: the simulator's shared library: the strict flags, position-independent, no fused multiply-adds
BUILD_FLAGS = STRICT_FLAGS + ("-ffp-contract=off", "-fPIC", "-shared")
#: a compile taking longer than this is stopped (the paper's export compiles in a few seconds)
COMPILE_TIMEOUT_S = 600
#: the shim's name in the private folder
SHIM_NAME = "mrtrack_sim_shim.c"


def find_compiler() -> str:
    """The C compiler's path: ``$CC`` (a name on PATH or a path) or ``cc``; InputError when there is none."""
    name = os.environ.get("CC", "").strip() or "cc"
    found = shutil.which(name)
    if not found:
        raise InputError(f"no C compiler found: {name!r} is not on PATH (install one, e.g. gcc, or set CC)")
    return found


@functools.lru_cache(maxsize=8)
def _version(cc: str) -> str:
    try:
        out = subprocess.run([cc, "--version"], capture_output=True, text=True, timeout=60, env=_compile_env())
        return out.stdout or out.stderr
    except (OSError, subprocess.SubprocessError) as exc:
        raise InputError(f"the C compiler {cc} does not run ({exc})") from None


def _identity(cc: str) -> str:
    """The compiler as the cache key sees it: its path, the file it resolves to (size, mtime), --version."""
    real = os.path.realpath(cc)
    try:
        info = os.stat(real)
        where = f"{real} {info.st_size} {info.st_mtime_ns}"
    except OSError:
        where = real
    return f"{cc}\n{where}\n{_version(cc)}"


#: the variables of the compiler's environment that are kept (no CPATH, C_INCLUDE_PATH, GCC_EXEC_PREFIX,
#: COMPILER_PATH, LIBRARY_PATH, ...: nothing adds an include or library folder); LC_ALL=C and TMPDIR
#: (the private folder) are set
KEPT_ENV = ("PATH",)


def _compile_env(tmp: str | None = None) -> dict[str, str]:
    """The compiler's environment: :data:`KEPT_ENV`, LC_ALL=C, and TMPDIR=``tmp`` when given."""
    env = {k: os.environ[k] for k in KEPT_ENV if k in os.environ}
    env["LC_ALL"] = "C"
    if tmp:
        env["TMPDIR"] = tmp
    return env


def _compile(cc: str, args: list[str], what: str, cwd: str) -> None:
    """Run ``cc args`` in the private folder ``cwd``; InputError with the compiler's first error line."""
    try:
        out = subprocess.run([cc, *args], capture_output=True, text=True, timeout=COMPILE_TIMEOUT_S, cwd=cwd,
                             env=_compile_env(cwd))
    except subprocess.TimeoutExpired:
        raise InputError(f"compiling {what} took longer than {COMPILE_TIMEOUT_S} s") from None
    except OSError as exc:
        raise InputError(f"the C compiler {cc} does not run ({exc.strerror or exc})") from None
    if out.returncode != 0:
        lines = [ln for ln in (out.stderr or out.stdout).splitlines() if "error" in ln] or (out.stderr or "").splitlines()
        first = lines[0].strip() if lines else f"exit status {out.returncode}"
        raise InputError(f"compiling {what} failed: {first[:300]}")


def private_copy(sources: Sources, tmp: str, shim: bool) -> dict[str, bytes]:
    """Write the export's two files (and the shim when ``shim``) into the private folder ``tmp``;
    returns {name: bytes} of every file written: the inputs of the compile."""
    files = {HEADER: sources.header, SOURCE: sources.source}
    if shim:
        files[SHIM_NAME] = c_source.SHIM.encode()
    for name, data in files.items():
        fd = os.open(os.path.join(tmp, name), os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o600)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
    return files


def build_key(files: dict[str, bytes], flags: tuple[str, ...], cc: str) -> str:
    """sha256 (hex) of every input of a compile: each file's name and bytes, the flags, the environment
    given to the compiler (without the private folder's name) and the compiler's identity."""
    digest = hashlib.sha256(b"mrtrack controller build 2\0")
    parts = [name.encode() + b"\0" + hashlib.sha256(data).digest() for name, data in sorted(files.items())]
    env = "\0".join(f"{k}={v}" for k, v in sorted(_compile_env().items()))
    for part in (*parts, "\0".join(flags).encode(), env.encode(), _identity(cc).encode()):
        digest.update(hashlib.sha256(part).digest())
    return digest.hexdigest()


def _private_folder() -> tempfile.TemporaryDirectory:
    """A new folder only this user can read (mkdtemp: mode 0700), removed at the end of the block."""
    return tempfile.TemporaryDirectory(prefix="mrtrack-cc-")


def check_compiles(folder: str | Path, flags: tuple[str, ...] = STRICT_FLAGS) -> int:
    """Compile the export in ``folder`` to an object file with ``flags`` (default the strict set);
    returns the object's size in bytes. InputError with the compiler's first error line otherwise."""
    sources = read_sources(folder)
    cc = find_compiler()
    with _private_folder() as tmp:
        private_copy(sources, tmp, shim=False)
        obj = os.path.join(tmp, "mrtrack_controller.o")
        _compile(cc, [*flags, "-c", SOURCE, "-o", obj], str(Path(folder) / SOURCE), tmp)
        return os.stat(obj).st_size


def build_shared(folder: str | Path) -> Path:
    """The shared library of the export in ``folder`` with the simulator's shim, compiled once per
    :func:`build_key` into ``$MRTRACK_CACHE/controllers/`` (module docstring)."""
    return _build(read_sources(folder), str(Path(folder) / SOURCE))


def _build(sources: Sources, what: str) -> Path:
    """The cached library of the checked ``sources`` (``what`` names them in errors)."""
    from core.cache_dir import cache_root

    cc = find_compiler()
    root = cache_root() / "controllers"
    root.mkdir(parents=True, exist_ok=True)
    with _private_folder() as tmp:
        files = private_copy(sources, tmp, shim=True)
        lib = root / f"mrtrack-{build_key(files, BUILD_FLAGS, cc)[:32]}.so"
        if lib.is_file():
            return lib
        fd, out = tempfile.mkstemp(dir=root, prefix=f".{lib.name}.", suffix=".tmp")
        os.close(fd)
        try:
            _compile(cc, [*BUILD_FLAGS, SOURCE, SHIM_NAME, "-o", out, "-lm"], what, tmp)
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
        sources = read_sources(folder)
        self.library = _build(sources, str(self.folder / SOURCE))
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
        if self.design_hash != sources.design_hash or self.sizes != sources.sizes:
            raise InputError(f"{self.folder}: the library states the design hash {self.design_hash} and sizes "
                             f"{self.sizes}, its C tables give {sources.design_hash} and {sources.sizes}: export again")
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
