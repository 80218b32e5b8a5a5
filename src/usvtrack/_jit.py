"""The one compilation policy of the package's kernels.

* ``cache=True`` keeps compiled code on disk, so a new process does not recompile.
* Numba validates a cached function against its own source file only, not against the files of
  the functions it calls (and inlines): editing ``rbf.py`` would leave a stale copy of the old RBF
  code inside the cached simulation kernel. So the cache lives in a directory named after a hash
  of every package source that defines kernels — any change to any of them gets a fresh cache
  (editing plots or the CLI does not). The directory is
  ``$USVTRACK_CACHE_DIR`` if set, else ``$NUMBA_CACHE_DIR/usvtrack-<hash>`` if that is set, else
  ``$XDG_CACHE_HOME/usvtrack/numba-<hash>`` (``~/.cache`` by default).
* ``error_model="numpy"``: a float division by zero gives inf/nan instead of raising — every
  kernel result is tested for finiteness and reported as a status — which removes a branch from
  every division in the hot loop.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba
from numba import njit

__all__ = ["kernel", "cache_dir"]


def _source_hash() -> str:
    h = hashlib.sha256(numba.__version__.encode())
    for path in sorted(Path(__file__).parent.glob("*.py")):
        text = path.read_bytes()
        if b"@kernel" in text or path.name == "_jit.py":
            h.update(path.name.encode())
            h.update(text)
    return h.hexdigest()[:16]


def cache_dir() -> Path:
    """Where the compiled kernels of this exact source tree are cached."""
    if os.environ.get("USVTRACK_CACHE_DIR"):
        return Path(os.environ["USVTRACK_CACHE_DIR"])
    tag = _source_hash()
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"]) / f"usvtrack-{tag}"
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "usvtrack" / f"numba-{tag}"


def _usable(path: Path) -> Path:
    """``path`` if it can hold the cache, else a per-user directory under the temp dir."""
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".probe-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
        return path
    except OSError:
        import tempfile

        fallback = Path(tempfile.gettempdir()) / f"usvtrack-numba-{os.getuid()}" / path.name
        fallback.mkdir(parents=True, exist_ok=True)
        return fallback


numba.config.CACHE_DIR = str(_usable(cache_dir()))


def kernel(fn):
    """Compile ``fn`` as a cached nopython kernel."""
    return njit(cache=True, error_model="numpy")(fn)
