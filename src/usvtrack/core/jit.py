"""The one compilation policy of the package's kernels.

* ``cache=True`` keeps compiled code on disk, so a new process does not recompile.
* Numba validates a cached function against its own source file only, not against the files of
  the functions it calls (and inlines): editing ``control/rbf.py`` would leave a stale copy of the
  old RBF code inside the cached simulation loop. So the cache lives in a directory named after a
  hash of every package source that defines kernels, in every subpackage — any change to any of
  them gets a fresh cache (editing plots or the CLI does not). The directory is
  ``$USVTRACK_CACHE_DIR/numba-<hash>`` if that variable is set, else
  ``$NUMBA_CACHE_DIR/usvtrack-<hash>`` if that is set, else
  ``$XDG_CACHE_HOME/usvtrack/numba-<hash>`` (``~/.cache`` by default). If none of these can be
  written, a fresh private directory (``tempfile.mkdtemp``, mode 0700) serves this process only:
  never a predictable shared name, whose pickled index another local user could plant.
* ``error_model="numpy"``: a float division by zero gives inf/nan instead of raising — every
  kernel result is tested for finiteness and reported as a status — which removes a branch from
  every division in the hot loop.

Three helpers work on tuples of any length, the empty one included (a component without state):
:func:`all_finite`, :func:`store` and :func:`unflatten` (a case's arguments rebuilt from one row
of a batch's parameter array, see :mod:`usvtrack.sim.flat`).
"""

from __future__ import annotations

import functools
import hashlib
import math
import os
import tempfile
from pathlib import Path

import numba
from numba import njit, types
from numba.extending import overload

__all__ = ["kernel", "cache_dir", "source_hash", "all_finite", "store", "current_of",
           "unflatten", "write_once", "PACKAGE_ROOT"]

#: the ``usvtrack`` package directory
PACKAGE_ROOT = Path(__file__).resolve().parent.parent


def kernel_sources() -> list[Path]:
    """Every package source that defines compiled kernels (and this file)."""
    out = []
    for path in sorted(PACKAGE_ROOT.rglob("*.py")):
        text = path.read_bytes()
        if b"@kernel" in text or path.name == "jit.py":
            out.append(path)
    return out


@functools.cache
def source_hash() -> str:
    """Hash of numba's version and of every kernel source file of the package (read once per
    process: the package does not change under a running process)."""
    h = hashlib.sha256(numba.__version__.encode())
    for path in kernel_sources():
        h.update(str(path.relative_to(PACKAGE_ROOT)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def write_once(path: Path, text: str) -> None:
    """Write generated source ``text`` to ``path`` atomically unless it is already there (numba
    keys its cache on the file's time stamp: rewriting an identical file would invalidate it)."""
    if path.exists() and path.read_text(encoding="utf-8") == text:
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def cache_dir() -> Path:
    """Where the compiled kernels of this exact source tree are cached."""
    tag = source_hash()
    if os.environ.get("USVTRACK_CACHE_DIR"):
        return Path(os.environ["USVTRACK_CACHE_DIR"]) / f"numba-{tag}"
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"]) / f"usvtrack-{tag}"
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "usvtrack" / f"numba-{tag}"


def _usable(path: Path) -> Path:
    """``path`` if it can hold the cache, else a private directory for this process."""
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".probe-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
        return path
    except OSError:
        return Path(tempfile.mkdtemp(prefix="usvtrack-numba-"))


#: the cache directory in use by this process
CACHE_DIR = _usable(cache_dir())
numba.config.CACHE_DIR = str(CACHE_DIR)


def kernel(fn=None, *, inline: bool = False):
    """Compile ``fn`` as a cached nopython kernel (``@kernel``). ``@kernel(inline=True)``
    also inlines it into every caller at numba's level, whatever its size: the branch-free
    functions of :mod:`usvtrack.core.vmath`, so that a loop over them has no call left and
    LLVM can vectorise it."""
    def wrap(f):
        return njit(cache=True, error_model="numpy", inline="always" if inline else "never")(f)

    return wrap if fn is None else wrap(fn)


def all_finite(values):  # pragma: no cover - replaced by the overload in compiled code
    """True if every element of the tuple ``values`` is finite (True for ``()``)."""
    return all(math.isfinite(v) for v in values)


@overload(all_finite)
def _all_finite(values):
    if len(values) == 0:
        return lambda values: True

    def impl(values):
        ok = True
        for i in range(len(values)):
            ok = ok and math.isfinite(values[i])
        return ok

    return impl


def current_of(w):  # pragma: no cover - replaced by the overload in compiled code
    """The earth-frame current ``(V_cx, V_cy)`` of a disturbance's stage output: its 4th and
    5th values, or ``(0, 0)`` for a disturbance of forces alone (3 values)."""
    return (w[3], w[4]) if len(w) == 5 else (0.0, 0.0)


@overload(current_of)
def _current_of(w):
    if len(w) == 5:
        return lambda w: (w[3], w[4])
    return lambda w: (0.0, 0.0)


def store(rec, row, off, values):  # pragma: no cover - replaced by the overload
    """Write the tuple ``values`` into ``rec[row, off:]``; returns the next offset."""
    for i, v in enumerate(values):
        rec[row, off + i] = v
    return off + len(values)


@overload(store)
def _store(rec, row, off, values):
    if len(values) == 0:
        return lambda rec, row, off, values: off

    def impl(rec, row, off, values):
        for i in range(len(values)):
            rec[row, off + i] = values[i]
        return off + len(values)

    return impl


def unflatten(proto, row, off):  # pragma: no cover - replaced by the overload in compiled code
    """A value of ``proto``'s structure (nested tuples of numbers and arrays) with its numbers
    read from ``row[off:]`` in :func:`usvtrack.sim.flat.flatten` order; arrays are ``proto``'s
    own. Returns ``(value, next offset)``."""
    raise NotImplementedError("unflatten runs in compiled code only")


def _rebuild(ty, expr: str, count: list[int]) -> str:
    """Source of the expression that rebuilds a value of numba type ``ty``."""
    if isinstance(ty, types.BaseTuple):
        return "(" + "".join(_rebuild(t, f"{expr}[{i}]", count) + ", "
                             for i, t in enumerate(ty.types)) + ")"
    if isinstance(ty, (types.Boolean, types.Integer, types.Float)):
        j = count[0]
        count[0] += 1
        if isinstance(ty, types.Boolean):
            return f"(row[off + {j}] != 0.0)"
        if isinstance(ty, types.Integer):
            return f"int(row[off + {j}])"
        return f"row[off + {j}]"
    return expr  # an array (or anything else that is not a number): the prototype's own


@overload(unflatten)
def _unflatten(proto, row, off):
    count = [0]
    body = _rebuild(proto, "proto", count)
    src = f"def impl(proto, row, off):\n    return {body}, off + {count[0]}\n"
    ns: dict = {}
    exec(src, ns)  # noqa: S102 - generated from the type alone, no user text
    return ns["impl"]
