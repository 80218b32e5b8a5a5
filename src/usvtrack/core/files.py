"""Outputs that appear whole or not at all.

:func:`atomic_dir` hands out a fresh directory beside the target; only when the block that fills
it finishes is it moved into place (replacing the old target, with ``overwrite``). A failure, an
exception or Ctrl-C in between removes it, so a reader never sees half a run, export or report.
:func:`atomic_file` does the same for one file. :func:`check_out` validates an ``--out`` path
without creating anything. What they create has the permissions the user's umask gives
(``tempfile`` makes its directories 0700 and its files 0600: they are widened to ``0777 & ~umask``
and ``0666 & ~umask``, like any Unix tool's output).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from .params import ConfigError

__all__ = ["atomic_dir", "atomic_file", "check_out", "umask"]


def umask() -> int:
    """The process's umask (read by setting it and setting it back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def check_out(path: str | Path, overwrite: bool = False, option: str = "--out",
              replace: str | None = "--overwrite to replace it") -> Path:
    """Validate an output directory: not empty text, not a file, and empty or absent unless
    ``overwrite``. Creates nothing. ``replace``: how the command replaces a directory, named in
    the error (None: it does not)."""
    if str(path).strip() == "":
        raise ConfigError(option, str(path), "must name a directory (it is empty)")
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise ConfigError(option, str(path), "must be a directory (a file of that name exists)")
    if out.is_dir() and any(out.iterdir()) and not overwrite:
        raise ConfigError(option, str(path), "exists and is not empty: choose another "
                          "directory" + (f", or {replace}" if replace else ""))
    parent = out.resolve().parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK):
        raise ConfigError(option, str(path), f"cannot be created ({parent} is not a writable "
                          "directory)")
    return out


@contextlib.contextmanager
def atomic_dir(target: str | Path, overwrite: bool = False) -> Iterator[Path]:
    """Yield an empty directory beside ``target``; move it into place when the block ends.

    ``overwrite`` allows replacing an existing non-empty ``target`` (it is removed only once
    the new one is complete).
    """
    target = check_out(target, overwrite)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.partial-", dir=target.parent))
    os.chmod(tmp, 0o777 & ~umask())
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    _swap(tmp, target)


def _swap(new: Path, target: Path) -> None:
    old = None
    if target.exists():
        old = target.with_name(f".{target.name}.old-{os.getpid()}")
        os.replace(target, old)
    os.replace(new, target)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


@contextlib.contextmanager
def atomic_file(target: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``target``; rename it onto ``target`` when the block
    ends (a failure leaves ``target`` as it was)."""
    target = Path(target)
    if target.is_dir():
        raise ConfigError("--to", str(target), "must be a file (a directory of that name exists)")
    if not target.parent.is_dir():
        raise ConfigError("--to", str(target), f"cannot be written: {target.parent} is not a "
                          "directory")
    fd, name = tempfile.mkstemp(prefix=f".{target.name}.partial-", dir=target.parent)
    os.close(fd)
    tmp = Path(name)
    os.chmod(tmp, 0o666 & ~umask())
    try:
        yield tmp
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    os.replace(tmp, target)
