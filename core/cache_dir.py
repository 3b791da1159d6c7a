"""The folder of core's disk caches, ``$MRTRACK_CACHE`` (default ``~/.cache/mrtrack``), and its seed.

Two caches live there: the compiled kernels (``numba/<fingerprint>/``, core.jit) and the design
families (``family-<key>.npz`` and ``.json``, core.rotorcraft.design_cache). Both are written by the process
that needs them, so the folder must be writable: numba refuses a cache folder it cannot write to
("cannot cache function ...: no locator available").

Seed. An install whose own files are read-only (a container image run with ``--read-only``) ships the
caches it made at build time in a folder named by ``$MRTRACK_CACHE_SEED``, laid out as the cache
folder. On first use in a process, every seed file that the cache folder lacks is copied into it,
each written whole under a temporary name and then renamed, so processes starting together (the server
and its workers) never see half a file. Files already in the cache folder are left as they are. The
seed of the Docker image is about 3 MB: copying it takes milliseconds, and the first flight loads
machine code instead of compiling for 15 s. numba still checks every cached kernel against its
source file (timestamp and size), so a seed made from other sources is recompiled, never run.

Size limits. Each folder bounded by eviction reads its limit from an environment variable in megabytes
(``$MRTRACK_CACHE_MB`` for the design cache, ``$MRTRACK_EXPORT_MB`` for the dashboard's export folder),
parsed once here (:func:`megabytes_from_env`): empty, unparsable or non-finite means the default, a
negative value means zero.
"""

from __future__ import annotations

import functools
import math
import os
import shutil
import tempfile
from pathlib import Path

__all__ = ["cache_root", "megabytes_from_env"]


def cache_root() -> Path:
    """``$MRTRACK_CACHE`` (default ``~/.cache/mrtrack``), read at each call, seeded from
    ``$MRTRACK_CACHE_SEED`` when that is set, once per process and pair of folders (module docstring)."""
    root = Path(os.environ.get("MRTRACK_CACHE", Path.home() / ".cache" / "mrtrack"))
    seed = os.environ.get("MRTRACK_CACHE_SEED", "").strip()
    if seed:
        _copy_missing(Path(seed), root)
    return root


def megabytes_from_env(name: str, default_mb: float) -> float:
    """The size limit ``$name`` gives in megabytes (1 MB = 10^6 bytes), as bytes: ``max(mb, 0) * 1e6``;
    unset, empty, unparsable or not finite: ``default_mb * 1e6``. Read at each call."""
    raw = os.environ.get(name, "")
    try:
        mb = float(raw) if raw.strip() else default_mb
    except ValueError:
        mb = default_mb
    return max(mb, 0.0) * 1e6 if math.isfinite(mb) else default_mb * 1e6


@functools.cache
def _copy_missing(seed: Path, root: Path) -> None:
    """Copy each regular file under ``seed`` that ``root`` lacks (same relative path); symlinks are
    not followed. A seed that is absent or unreadable only means a cold cache, never an error."""
    if not seed.is_dir() or seed.resolve() == root.resolve():
        return
    for folder, _dirs, files in os.walk(seed):
        rel = Path(folder).relative_to(seed)
        for name in files:
            src, dst = Path(folder, name), root / rel / name
            if src.is_symlink() or not src.is_file() or dst.exists():
                continue
            try:
                dst.parent.mkdir(parents=True, exist_ok=True)
                fd, tmp = tempfile.mkstemp(dir=dst.parent, prefix=f".{name}.", suffix=".seed")
                with os.fdopen(fd, "wb") as out, open(src, "rb") as inp:
                    shutil.copyfileobj(inp, out)
                os.replace(tmp, dst)
            except OSError:
                try:
                    os.unlink(tmp)
                except (OSError, UnboundLocalError):
                    pass
