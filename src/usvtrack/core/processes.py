"""Child processes started the package's way, and what ends them: pools of workers
(:func:`process_pool`, :func:`stop_pool`) and a generator run in a child (:class:`ProcessStream`).

Processes start by ``fork`` where the platform has it (user scripts need no
``if __name__ == "__main__"`` guard, and children inherit the loaded modules and compiled
kernels), by ``spawn`` elsewhere. Every child ignores Ctrl-C, which is its parent's to handle,
and ends when its parent dies, however it dies.

Nothing of the package's numerics is imported here, so a command can start a child before it
loads them: ``usvtrack paper`` starts its simulation process first, and imports matplotlib
meanwhile.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor
from typing import Any

__all__ = ["process_pool", "stop_pool", "ProcessStream", "WorkerError"]


def process_pool(workers: int, initializer: Callable[[], Any] | None = None
                 ) -> ProcessPoolExecutor:
    """A pool of ``workers`` processes started the package's way (see the module docstring),
    each running ``initializer`` (if given) when it starts.

    Workers end when the process that started them dies, however it dies (``kill -9``
    included): none is left behind idle.
    """
    return ProcessPoolExecutor(max_workers=workers, mp_context=_context(),
                               initializer=_start_worker, initargs=(os.getpid(), initializer))


def _context():
    """The package's start method: ``fork`` where the platform has it, else ``spawn``."""
    method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
    return multiprocessing.get_context(method)


def _start_worker(parent: int, initializer: Callable[[], Any] | None) -> None:
    _die_with_parent(parent)
    if initializer is not None:
        initializer()


def stop_pool(pool: ProcessPoolExecutor, timeout: float = 5.0) -> None:
    """End the workers of ``pool`` now (SIGTERM), not after their tasks, and wait until they are
    gone, so that nothing a worker was writing is written after this returns; queued tasks are
    cancelled."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    for proc in procs:
        proc.terminate()
    for proc in procs:
        proc.join(timeout)
    pool.shutdown(wait=False, cancel_futures=True)


class WorkerError(Exception):
    """A worker process failed (its exception, by type and message) or died."""

    def __eq__(self, other: object) -> bool:
        return type(other) is type(self) and self.args == other.args

    __hash__ = Exception.__hash__


class ProcessStream:
    """Run the generator function ``target(*args)`` in a child process started the package's
    way (:meth:`start`), and iterate here over what it yields, in order, as it yields it
    (through a pipe: this process needs no thread for it).

    The child ignores SIGINT and ends with this process, as pool workers do
    (:func:`process_pool`). Its exception is raised here as a :class:`WorkerError` naming it;
    so is its death.
    """

    def __init__(self, target: Callable[..., Iterator[Any]], *args: Any) -> None:
        ctx = _context()
        self._recv, self._send = ctx.Pipe(duplex=False)
        self._proc = ctx.Process(target=_stream_child, daemon=True,
                                 args=(self._send, os.getpid(), target, args))

    def start(self) -> None:
        self._proc.start()
        self._send.close()  # the child's end: EOF here once the child is gone

    def __iter__(self) -> Iterator[Any]:
        while True:
            try:
                kind, item = self._recv.recv()
            except EOFError:
                self._proc.join(1.0)
                raise WorkerError(f"the process died (exit status {self._proc.exitcode}; "
                                  "killed, or out of memory?)") from None
            if kind == "done":
                self._proc.join()
                return
            if kind == "error":
                raise WorkerError(item)
            yield item

    def stop(self, timeout: float = 5.0) -> None:
        """End the child now (SIGTERM), if it was started, and wait until it is gone."""
        if self._proc.pid is not None:
            self._proc.terminate()
            self._proc.join(timeout)


def _stream_child(send, parent: int, target: Callable[..., Iterator[Any]], args: tuple) -> None:
    _die_with_parent(parent)
    try:
        for item in target(*args):
            send.send(("item", item))
    except Exception as exc:
        send.send(("error", f"{type(exc).__name__}: {exc}"))
    else:
        send.send(("done", None))
    finally:
        send.close()


def _die_with_parent(parent: int) -> None:
    """In a worker: end when ``parent`` dies. Linux delivers SIGTERM on the parent's death
    (``prctl(PR_SET_PDEATHSIG)``); elsewhere, and as a second line, a thread checks once a
    second whether the worker has been handed to another parent."""
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG = 1
        except (OSError, AttributeError):  # pragma: no cover - no prctl in this libc
            pass
    if os.getppid() != parent:  # it died before the line above took effect
        os._exit(1)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not the parent's handler: SIGTERM ends it

    def watch() -> None:
        while True:
            time.sleep(1.0)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="usvtrack-parent-watch", daemon=True).start()
