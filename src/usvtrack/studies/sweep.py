"""Run a study into a results store that survives crashes, locally or on a Dask cluster.

The store is one SQLite file, ``DIR/results.sqlite``: a ``meta`` table (the study's identity and
text) and a ``cases`` table with one row per finished case — id, index, seed, the varied values,
every summary metric, status and wall time. Rows are written by the coordinating process only,
one transaction per finished chunk (``INSERT OR IGNORE`` on the case id), in WAL mode: a process
killed at any moment, even inside a write, leaves the store with whole chunks only, and running the
same command again computes exactly the cases that are missing. Cases are deterministic (each has
its own seed), so a resumed study holds the same ids and the same numbers as one run straight
through, whichever back end and however many workers ran them.
"""

from __future__ import annotations

import contextlib
import functools
import json
import math
import os
import shutil
import sqlite3
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from ..config import dumps, loads
from ..core.files import atomic_dir, atomic_file, check_out
from ..core.jit import source_hash
from ..core.params import ConfigError
from ..core.status import LEGACY_LABELS
from ..outputs.tables import write_table
from ..sim.batch import process_pool, run_summary, stop_pool
from .arrays import ArrayCases
from .rows import METRICS, Rows, row_names, store_row
from .study import Study, load_study, loads_study

__all__ = ["run_study", "open_store", "Store", "rerun_case", "export", "METRICS"]

_SQL_TYPES = {"status": "TEXT", "message": "TEXT", "failure": "TEXT", "warnings": "TEXT",
              "samples": "INTEGER",
              "transmissions_u": "INTEGER", "transmissions_r": "INTEGER"}
STORE = "results.sqlite"


# ----------------------------------------------------------------------------------------------
# store
# ----------------------------------------------------------------------------------------------
class Store:
    """The SQLite results store of one study directory."""

    def __init__(self, path: Path, study: Study, timeout: float = 60.0) -> None:
        self.path = path
        self.study = study
        self.db = sqlite3.connect(path, timeout=timeout, isolation_level=None)
        self.db.execute("PRAGMA journal_mode=WAL")
        self.db.execute("PRAGMA synchronous=NORMAL")
        self.columns = study.columns

    @staticmethod
    def _q(name: str) -> str:
        return '"' + name.replace('"', '""') + '"'

    def create(self) -> None:
        """Schema and study identity, in one transaction: a process killed while creating the
        store leaves either nothing or the whole schema."""
        cols = ", ".join(f"{self._q(c)}" for c in self.columns)
        cols = (cols + ", ") if cols else ""
        with self.transaction():
            self.db.execute("CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT)")
            metrics = ", ".join(f"{m} {_SQL_TYPES.get(m, 'REAL')}" for m in METRICS)
            self.db.execute(f"""
                CREATE TABLE IF NOT EXISTS cases (
                case_id TEXT PRIMARY KEY, idx INTEGER UNIQUE, seed TEXT, {cols}
                {metrics}, wall_s REAL)""")
            self._add_new_metrics()
            for k, v in (("digest", self.study.digest), ("study", self.study.text),
                         ("base", base_text(self.study)), ("version", __version__),
                         ("source_hash", source_hash()),
                         ("name", self.study.name), ("n_cases", str(self.study.n_cases)),
                         ("columns", json.dumps(list(self.columns)))):
                self.db.execute("INSERT OR IGNORE INTO meta VALUES (?, ?)", (k, v))

    def _add_new_metrics(self) -> None:
        """Give a store written by an earlier version the metrics it lacks (NULL in its
        rows), so that it resumes and reads as it did."""
        have = {r[1] for r in self.db.execute("PRAGMA table_info(cases)")}
        for m in METRICS:
            if m not in have:
                self.db.execute(f"ALTER TABLE cases ADD COLUMN {m} "
                                f"{_SQL_TYPES.get(m, 'REAL')}")

    @contextlib.contextmanager
    def transaction(self):
        self.db.execute("BEGIN IMMEDIATE")
        try:
            yield
        except BaseException:
            self.db.execute("ROLLBACK")
            raise
        self.db.execute("COMMIT")

    def meta(self, key: str) -> str | None:
        """A value of the ``meta`` table (``None`` if absent, or if the store has no schema yet:
        a run killed before it committed one)."""
        return _meta(self.db, key)

    def finished(self) -> set[int]:
        return {r[0] for r in self.db.execute("SELECT idx FROM cases")}

    def write(self, rows: Rows) -> int:
        """Insert finished cases in one transaction; returns how many were new."""
        if rows.names != row_names(self.study):
            raise ValueError("rows of another study's columns")
        names = rows.names
        sql = (f"INSERT OR IGNORE INTO cases ({', '.join(self._q(n) for n in names)}) "
               f"VALUES ({', '.join('?' for _ in names)})")
        before = self.db.total_changes
        with self.transaction():
            self.db.executemany(sql, rows.values)
        return self.db.total_changes - before

    def frame(self):
        """All finished cases as a :class:`pandas.DataFrame`, ordered by case index."""
        import pandas as pd

        df = pd.read_sql_query("SELECT * FROM cases ORDER BY idx", self.db)
        if "status" in df:  # a store of an earlier version: its labels as they are now
            df["status"] = df["status"].replace(LEGACY_LABELS)
        return df

    def close(self) -> None:
        self.db.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _meta(db: sqlite3.Connection, key: str) -> str | None:
    try:
        row = db.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
    except sqlite3.OperationalError as exc:
        if "no such table" in str(exc):  # a store killed before it had a schema
            return None
        raise ConfigError("DIR", str(db_path(db)), f"cannot read {STORE}: {exc} (another "
                          "process may hold it; try again when it has finished)") from None
    return None if row is None else row[0]


def db_path(db: sqlite3.Connection) -> str:
    """The file of an open SQLite connection."""
    return db.execute("PRAGMA database_list").fetchone()[2]


def stored_digest(out: str | Path) -> str | None:
    """The digest of the study stored in ``out`` (None if there is none)."""
    path = Path(out) / STORE
    if not path.is_file():
        return None
    with contextlib.closing(sqlite3.connect(path, timeout=60)) as db:
        return _meta(db, "digest")


def base_text(study: Study) -> str:
    """The study's resolved base scenario (before ``[set]``) as TOML, as the store keeps it."""
    return dumps(study.source_base if study.source_base is not None else study.base)


def _discard(out: Path) -> None:
    for p in out.glob(STORE + "*"):
        p.unlink()
    shutil.rmtree(out / "timeseries", ignore_errors=True)


def open_store(out: str | Path, study: Study | None = None, *, force_new: bool = False,
               timeout: float = 60.0) -> Store:
    """Open (or create) the store of ``out``.

    Without ``study`` the study is read back from the store. With it, an existing store must
    belong to the same study (same cases and values) unless ``force_new`` discards it.
    ``timeout`` is how long to wait for a lock another process holds.
    """
    out = Path(out)
    path = out / STORE
    if study is None:
        if not path.exists():
            raise ConfigError("DIR", str(out), f"holds no study ({STORE} not found)")
        with contextlib.closing(sqlite3.connect(path, timeout=timeout)) as db:
            text = _meta(db, "study")
            base = _meta(db, "base")
        if text is None:
            raise ConfigError("DIR", str(out), f"holds no study ({STORE} has no study recorded)")
        root = out / ".study-root"
        root = root.read_text().strip() if root.exists() else out
        # the store's own copy of the base: the study's file may have been edited or removed
        study = loads_study(text, root, base=loads(base) if base else None, validate=False)
        return Store(path, study, timeout)
    out.mkdir(parents=True, exist_ok=True)
    if path.exists():
        store = Store(path, study)
        digest = store.meta("digest")
        made_by = (store.meta("version"), store.meta("source_hash"))
        if digest is not None and made_by != (__version__, source_hash()):
            store.close()
            if not force_new:
                raise ConfigError("STUDY", study.name, f"was stored in {out} by usvtrack "
                                  f"{made_by[0] or '0.1'} (kernel sources {made_by[1] or '?'}); "
                                  f"this is {__version__} ({source_hash()}): results of two "
                                  "code versions must not mix; use another --out, or "
                                  "--force-new to discard the stored results")
            digest = None
            _discard(out)
        if digest is not None and digest != study.digest:
            store.close()
            if not force_new:
                raise ConfigError("STUDY", study.name, f"differs from the study already in "
                                  f"{out} (its cases or values changed); use another --out, "
                                  "or --force-new to discard the stored results")
            _discard(out)
        elif digest is not None:
            store.create()
            return store
    store = Store(path, study)
    store.create()
    return store


# ----------------------------------------------------------------------------------------------
# running cases (in any process)
# ----------------------------------------------------------------------------------------------
@functools.lru_cache(maxsize=4)
def _study_from(text: str, root: str, base: str) -> Study:
    return loads_study(text, root, base=loads(base), validate=False)


@functools.lru_cache(maxsize=4)
def _arrays_of(text: str, root: str, base: str) -> ArrayCases | None:
    return ArrayCases.of(_study_from(text, root, base))


def run_chunk(text: str, root: str, base: str, arrays: bool, indices: list[int],
              keep_dir: str | None = None) -> Rows:
    """Run cases of the study given by its text and its base scenario's TOML; returns their
    store rows, made ready for the store here (the main process only inserts them). A case
    that raises is recorded with status ``error`` and the error as its message: it never breaks
    the pool.

    Runs in worker processes (local pool or Dask); the study is parsed once per process.
    Without kept time series, a study whose entries are numbers the kernels take as they are
    runs its cases as the rows of one array (:mod:`usvtrack.studies.arrays`) unless
    ``arrays`` is False; the per-case path gives the same rows.
    """
    study = _study_from(text, root, base)
    fast = _arrays_of(text, root, base) if arrays and not keep_dir else None
    if fast is not None:
        rows = fast.rows(indices, lambda k: _case_row(study, k, keep_dir))
        if rows is not None:
            return rows
    return Rows.of([_case_row(study, k, keep_dir) for k in indices], row_names(study))


def run_cases(text: str, root: str, base: str, arrays: bool, indices: list[int],
              keep_dir: str | None = None) -> list[dict[str, Any]]:
    """:func:`run_chunk`'s rows as dicts by column (values as stored): a chunk's rows as a
    caller reads them, e.g. to compare the array path (``arrays=True``) with the case-by-case
    path on the same cases (tests/test_arrays.py); the pool and Dask run :func:`run_chunk`."""
    return run_chunk(text, root, base, arrays, indices, keep_dir).dicts()


def _case_row(study: Study, k: int, keep_dir: str | None) -> dict[str, Any]:
    """The store row of case ``k``, the case built and run on its own."""
    t0 = time.perf_counter()
    try:
        cfg, values, _seed = study.case(k)
        summary = _run_one(cfg, keep_dir, study.case_id(k))
    except Exception as exc:  # recorded, never lost, never fatal to the pool
        values = {}
        summary = {m: None for m in METRICS}
        summary.update(status="error", message=f"{type(exc).__name__}: {exc}")
    return store_row(study, k, values, summary, time.perf_counter() - t0)


def _run_one(cfg, keep_dir: str | None, case_id: str) -> dict[str, Any]:
    if not keep_dir:
        return run_summary(cfg)
    from ..sim.simulate import simulate

    r = simulate(cfg)
    np.savez_compressed(Path(keep_dir) / f"{case_id}.npz", **{n: r[n] for n in r.names})
    return r.summary


def _chunks(todo: list[int], size: int) -> Iterator[list[int]]:
    for i in range(0, len(todo), size):
        yield todo[i:i + size]


class Progress:
    """Cases done, rate, ETA and failures; a bar on a terminal, plain lines otherwise."""

    def __init__(self, total: int, done: int, stream=None, every: float = 5.0) -> None:
        self.total, self.done, self.failed, self.new = total, done, 0, 0
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.t0 = time.monotonic()
        self.last = 0.0
        self.every = every

    def update(self, rows: Rows) -> None:
        self.done += len(rows)
        self.new += len(rows)
        self.failed += rows.failed
        now = time.monotonic()
        if self.tty or now - self.last >= self.every or self.done == self.total:
            self.last = now
            self._print(now)

    def _print(self, now: float) -> None:
        el = max(now - self.t0, 1e-9)
        rate = self.new / el
        left = self.total - self.done
        eta = left / rate if rate > 0 else float("inf")
        msg = (f"{self.done}/{self.total} cases, {rate:.1f} cases/s, "
               f"ETA {eta:.0f} s, not ok {self.failed}")
        if self.tty:
            width = 30
            fill = int(width * self.done / max(self.total, 1))
            print(f"\r[{'#' * fill}{'.' * (width - fill)}] {msg}   ", end="", file=self.stream,
                  flush=True)
            if self.done == self.total:
                print(file=self.stream)
        else:
            print(msg, file=self.stream, flush=True)


def run_study(study: Study | str | Path, out: str | Path, *, workers: int | None = None,
              dask: str | None = None, chunk_size: int | None = None,
              keep_timeseries: bool = False, force_new: bool = False, progress: bool = True,
              max_chunks: int | None = None, stream=None, dask_timeout: float = 10.0,
              arrays: bool = True) -> dict[str, Any]:
    """Run (or resume) a study into ``out``; returns counts.

    Parameters
    ----------
    study : Study or path
    out : path
        Study directory (created); holds ``results.sqlite``.
    workers : int, optional
        Local worker processes (default all CPUs); ignored with ``dask``.
    dask : str, optional
        ``"tcp://host:port"`` of a scheduler, or ``"local:N"`` to start a
        ``dask.distributed.LocalCluster`` of N single-threaded worker processes.
    chunk_size : int, optional
        Cases per task (default :func:`chunk_cases`).
    keep_timeseries : bool
        Also write each case's full record to ``out/timeseries/<case>.npz``.
    force_new : bool
        Discard an existing store of a different study.
    max_chunks : int, optional
        Stop after this many chunks (for tests and partial runs).
    dask_timeout : float
        Seconds to wait for a ``tcp://`` scheduler.
    arrays : bool
        Run the cases as rows of arrays where the study allows it
        (:mod:`usvtrack.studies.arrays`); ``False`` builds every case on its own. The rows
        are the same either way.
    """
    if not isinstance(study, Study):
        study = load_study(study)
    if dask is not None:
        check_dask(dask, dask_timeout)  # an error before anything is created
    root = study.root
    out = Path(out)
    with open_store(out, study, force_new=force_new) as store:
        (out / ".study-root").write_text(root)
        done = store.finished()
        todo = [k for k in range(study.n_cases) if k not in done]
        keep_dir = None
        if keep_timeseries:
            keep_dir = str(out / "timeseries")
            Path(keep_dir).mkdir(exist_ok=True)
        prog = Progress(study.n_cases, len(done), stream) if progress else None
        n_workers = workers or os.cpu_count() or 1
        size = chunk_size or chunk_cases(len(todo), n_workers, study.base.simulation.n_steps)
        chunks = list(_chunks(todo, size))
        if max_chunks is not None:
            chunks = chunks[:max_chunks]

        def sink(rows: Rows) -> None:
            store.write(rows)
            if prog:
                prog.update(rows)

        job = (study.text, root, base_text(study), arrays)
        if dask:
            _run_dask(dask, job, chunks, keep_dir, sink, dask_timeout)
        else:
            _run_local(n_workers, job, chunks, keep_dir, sink)
        finished = len(store.finished())
        return {"cases": study.n_cases, "finished": finished, "ran": finished - len(done),
                "remaining": study.n_cases - finished}


#: samples a task holds by default (about 0.1 s of simulation): below it, the fixed costs of
#: a task (its submission, the compiled call, the store's transaction) show (measured: a study
#: of 0.5 s cases ran at 16,000 cases/s in tasks of 64 cases, 19,300 in tasks of 256 or 1,024)
CHUNK_SAMPLES = 2**19


def chunk_cases(n: int, workers: int, n_steps: int) -> int:
    """Cases per task for ``n`` cases of ``n_steps`` steps on ``workers``: at least 64 cases or
    :data:`CHUNK_SAMPLES` samples, but at least 4 tasks per worker when there are fewer cases
    (so that the workers finish together)."""
    return max(1, min(max(64, CHUNK_SAMPLES // (n_steps + 1)), n // (4 * workers)))


def _run_local(workers: int, job: tuple[str, str, str], chunks: list[list[int]],
               keep_dir: str | None, sink: Callable) -> None:
    if workers == 1 or len(chunks) <= 1:
        for c in chunks:
            sink(run_chunk(*job, c, keep_dir))
        return
    from concurrent.futures import FIRST_COMPLETED, wait
    from concurrent.futures.process import BrokenProcessPool

    left = list(chunks)
    interrupted: list[BaseException] = []
    for attempt in range(4):  # a worker that dies breaks the pool: start a new one, retry
        written: set[int] = set()
        try:
            with process_pool(workers) as pool:
                try:
                    it = iter(enumerate(left))
                    pending = {pool.submit(run_chunk, *job, c, keep_dir): i
                               for i, c in _take(it, 2 * workers)}
                    while pending:
                        done, _ = wait(pending, return_when=FIRST_COMPLETED)
                        for f in done:
                            i = pending.pop(f)
                            sink(f.result())
                            written.add(i)
                            for j, c in _take(it, 1):
                                pending[pool.submit(run_chunk, *job, c, keep_dir)] = j
                except BaseException as exc:
                    if not isinstance(exc, Exception):  # Ctrl-C, SIGTERM: stop the workers
                        interrupted.append(exc)
                        stop_pool(pool)  # now, not after their chunks
                    raise
            return
        except BrokenProcessPool:
            if interrupted:  # the pool broke because it was stopped: the interrupt stands
                raise interrupted[0] from None
            if attempt == 3:
                raise
            left = [c for i, c in enumerate(left) if i not in written]
        except Exception:
            if interrupted:  # an error of the stopped pool's shutdown must not hide it
                raise interrupted[0] from None
            raise


def _take(it: Iterator, n: int) -> Iterable:
    for _ in range(n):
        try:
            yield next(it)
        except StopIteration:
            return


def check_dask(address: str, timeout: float | None = None) -> None:
    """Raise a ConfigError for a malformed ``--dask`` address, or (with ``timeout``) for a
    ``tcp://`` scheduler that does not answer within ``timeout`` seconds."""
    if _dask_spec(address) or timeout is None:
        return
    client = _connect(address, timeout)
    client.close()


def _quiet_dask() -> None:
    """Dask's own loggers print tracebacks for faults this module reports in one line."""
    import logging

    for name in ["distributed", *logging.root.manager.loggerDict]:
        if name.startswith("distributed"):
            logging.getLogger(name).setLevel(logging.CRITICAL)


def _connect(address: str, timeout: float):
    """A Dask client of the scheduler at ``address``, or a one-line ConfigError."""
    from dask.distributed import Client

    _quiet_dask()
    try:
        return Client(address, timeout=f"{timeout}s")
    except (OSError, TimeoutError) as exc:
        raise ConfigError("--dask", address, f"no Dask scheduler answered within {timeout:g} s "
                          f"(--dask-timeout): {type(exc).__name__}") from None


def _dask_spec(address: str) -> int:
    """Validate a ``--dask`` address; returns N for ``local:N``, 0 for a ``tcp://`` scheduler."""
    if address.startswith("local:"):
        try:
            n = int(address.split(":", 1)[1])
        except ValueError:
            n = 0
        if n < 1:
            raise ConfigError("--dask", address, "must be local:N with an integer N >= 1")
        return n
    if address.startswith("tcp://") and len(address) > len("tcp://"):
        return 0
    raise ConfigError("--dask", address, "must be tcp://HOST:PORT or local:N")


def _run_dask(address: str, job: tuple[str, str, str], chunks: list[list[int]],
              keep_dir: str | None, sink: Callable, timeout: float = 10.0) -> None:
    from concurrent.futures import CancelledError

    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:  # pragma: no cover - dask is a declared dependency
        raise ConfigError("--dask", address, "needs dask[distributed] installed") from None
    cluster = None
    n = _dask_spec(address)
    if n:
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address=None)
        client = Client(cluster)
    else:
        client = _connect(address, timeout)
    try:
        futures = [client.submit(run_chunk, *job, c, keep_dir, pure=False, retries=3)
                   for c in chunks]
        for f in as_completed(futures):
            try:
                rows = f.result()
            except (OSError, TimeoutError, CancelledError) as exc:
                raise ConfigError("--dask", address, "the scheduler went away during the study "
                                  f"({type(exc).__name__}); the finished cases are stored: run "
                                  "the same command again to resume") from None
            sink(rows)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


# ----------------------------------------------------------------------------------------------
# after the run
# ----------------------------------------------------------------------------------------------
def rerun_case(out: str | Path, case_id: str, dest: str | Path, *, figures: bool = True,
               format: str = "parquet", overwrite: bool = False):
    """Rerun one stored case alone and write its full outputs into ``dest`` (whole or not at
    all)."""
    from ..sim.simulate import simulate

    with open_store(out) as store:
        k = store.study.case_index(case_id)
        cfg, _values, _seed = store.study.case(k)
    check_out(dest, overwrite)
    r = simulate(cfg)
    with atomic_dir(dest, overwrite) as tmp:
        r.write(tmp, format=format)
        if figures:
            from ..outputs.plots import save_figures

            save_figures(r, tmp)
    return r


def export(out: str | Path, fmt: str = "parquet", dest: str | Path | None = None) -> Path:
    """Write the store's cases as ``cases.parquet`` or ``cases.csv`` (in ``out`` by default)."""
    if fmt not in ("parquet", "csv"):
        raise ConfigError("--format", fmt, "must be parquet or csv")
    with open_store(out) as store:
        df = store.frame()
    path = Path(dest) if dest else Path(out) / f"cases.{fmt}"
    with atomic_file(path) as tmp:
        if fmt == "parquet":
            df.to_parquet(tmp, index=False)
        else:
            df.to_csv(tmp, index=False)
    return path


REPORT_METRICS = ("max_R_n", "rms_R_e_last_50s", "transmissions_per_s_u",
                  "transmissions_per_s_r", "t_end")
METRIC_UNITS = {"max_R_n": "-", "rms_R_e_last_50s": "m", "transmissions_per_s_u": "1/s",
                "transmissions_per_s_r": "1/s", "t_end": "s", "final_R_e": "m",
                "effort_u": "", "effort_r": "", "saturated_s_u": "s", "saturated_s_r": "s"}


def _field_kinds(study: Study, df) -> dict[str, str]:
    """``number``, ``log`` (log-distributed draws or grids) or ``category`` (strings,
    booleans) for every stored column of the study's varied values."""
    out = {}
    for v in study.vary:
        for c in v.columns():
            values = v.arg if v.kind in ("values", "choice") else []
            if any(isinstance(x, (str, bool)) for x in values):
                out[c] = "category"
            elif v.kind in ("loguniform", "logspace"):
                out[c] = "log"
            else:
                out[c] = "number"
    return out


def _field_unit(study: Study, column: str) -> str:
    table, _, key = column.rpartition(".")
    if table == "polar":
        return {"distance": "m", "bearing": "rad", "heading": "rad"}[key]
    try:
        attr = study.base._locate(column, None)[0]
        return type(getattr(study.base, attr)).field_meta(key)["unit"]
    except (ConfigError, KeyError):
        return ""


def report(out: str | Path, metrics: Iterable[str] = REPORT_METRICS, worst: int = 10,
           worst_by: str = "max_R_n") -> Path:
    """Figures and ``report.md`` of a study: distributions, scatter plots against every varied
    field (categories for strings and booleans, log axes for log-distributed fields), outcome
    by status and by category, and the worst cases by ``worst_by`` (worst first) with the
    command that reruns each. ``DIR/report/`` and ``DIR/report.md`` appear whole or not at
    all."""
    out = Path(out)
    with open_store(out) as store:
        df = store.frame()
        study = store.study
    metrics = [m for m in metrics if m in df.columns]
    with atomic_dir(out / "report", overwrite=True) as figdir, \
            atomic_file(out / "report.md") as md:
        md.write_text(_report(df, study, out, figdir, metrics, worst, worst_by),
                      encoding="utf-8")
    return out / "report.md"


def _report(df, study: Study, out: Path, figdir: Path, metrics: list[str], worst: int,
            worst_by: str) -> str:
    import matplotlib.pyplot as plt

    from ..outputs.plots import ext, plot_study_metric, plot_study_scatter

    fields = [c for c in study.columns if c in df.columns]
    kinds = _field_kinds(study, df)
    units = {f: _field_unit(study, f) for f in fields}
    L = [f"# Study {study.name}", "",
         f"{len(df)} of {study.n_cases} cases finished (seed {study.seed}, "
         f"{study.replicates} replicate(s) per grid point); base scenario "
         f"`{study.base.name}`; varied: {', '.join(fields) or 'nothing'}.", "",
         "## Outcome by status", "", "| status | cases | share |", "|---|---|---|"]
    counts = df["status"].value_counts() if len(df) else {}
    for status, n in (counts.items() if len(df) else []):
        L.append(f"| {status} | {n} | {100 * n / len(df):.1f} % |")
    for f in (f for f in fields if kinds.get(f) == "category"):
        table = df.groupby([df[f].astype(str), "status"]).size().unstack(fill_value=0)
        L += ["", f"### By {f}", "", "| " + " | ".join([f, *table.columns]) + " |",
              "|" + "---|" * (len(table.columns) + 1)]
        L += ["| " + " | ".join([str(idx), *(str(int(x)) for x in row)]) + " |"
              for idx, row in table.iterrows()]
    L += _warnings(df)
    L += ["", "## Metrics", "", "| metric | min | median | p95 | max |", "|---|---|---|---|---|"]
    table = []
    for m in metrics:
        y = np.asarray(df[m], dtype=float)
        y = y[np.isfinite(y)]
        stats = ([float(y.min()), float(np.median(y)), float(np.percentile(y, 95)),
                  float(y.max())] if y.size else [None] * 4)
        table.append(dict(zip(("metric", "min", "median", "p95", "max"), [m, *stats],
                              strict=True)))
        L.append("| " + " | ".join([m, *(_num(v) for v in stats)]) + " |")
    write_table(table, ("metric", "min", "median", "p95", "max"), figdir / "metrics",
                caption=f"Study {study.name}: metrics over {len(df)} cases")
    write_table([{"status": s, "cases": int(n), "share": float(n / len(df))}
                 for s, n in (df["status"].value_counts().items() if len(df) else [])],
                ("status", "cases", "share"), figdir / "status",
                caption=f"Study {study.name}: outcome by status")
    L += ["", "Tables as CSV and booktabs LaTeX: `report/metrics.csv|tex`, "
          "`report/status.csv|tex`.", ""]
    for m in metrics:
        unit = METRIC_UNITS.get(m, "")
        bound = 1.0 if m == "max_R_n" else None
        figs = [(f"dist_{m}.{ext()}",
                 lambda m=m, u=unit, b=bound: plot_study_metric(df, m, u, b))]
        if fields:
            figs.append((f"scatter_{m}.{ext()}", lambda m=m, u=unit, b=bound: plot_study_scatter(
                df, m, fields, u, kinds, units, b)))
        for name, fn in figs:
            fig = fn()
            fig.savefig(figdir / name)
            plt.close(fig)
            L.append(f"![{name}](report/{name})")
    L += _worst(df, out, worst, worst_by)
    return "\n".join(L) + "\n"


def warning_counts(df) -> dict[str, list[str]]:
    """Case ids by warning kind (``chattering`` …) of a store's frame."""
    out: dict[str, list[str]] = {}
    if "warnings" not in df.columns:
        return out
    for cid, w in zip(df["case_id"], df["warnings"], strict=True):
        kinds = {text.split(":")[0] for text in (json.loads(w) if isinstance(w, str) and w
                                                 else [])}
        for kind in sorted(kinds):  # a case counts once per kind of warning
            out.setdefault(kind, []).append(cid)
    return out


def _warnings(df) -> list[str]:
    counts = warning_counts(df)
    L = ["", "## Warnings", ""]
    if not counts:
        return L + ["No case raised a warning (see docs/metrics.md for what is checked)."]
    L += ["| warning | cases | first cases |", "|---|---|---|"]
    L += [f"| {k} | {len(v)} | {', '.join(v[:5])} |" for k, v in counts.items()]
    return L


def _worst(df, out: Path, worst: int, by: str) -> list[str]:
    """The worst-cases table: every case that did not end ok (worst ``by`` first, at most
    ``worst``), then the ok cases with the highest ``by``."""
    L = ["", "## Worst cases", "",
         f"The cases that did not end `ok`, then the `ok` ones, each by {by}, worst first (at "
         f"most {worst} of each).", "", f"| case | status | {by} | t_end | rerun |",
         "|---|---|---|---|---|"]
    order = {"ascending": False, "na_position": "last"}
    bad = df[df["status"] != "ok"].sort_values(by, **order).head(worst)
    top = df[df["status"] == "ok"].sort_values(by, **order).head(worst)
    for _, r in list(bad.iterrows()) + list(top.iterrows()):
        L.append(f"| {r['case_id']} | {r['status']} | {_num(r[by])} | {_num(r['t_end'])} | "
                 f"`usvtrack sweep rerun {out} {r['case_id']} --out {r['case_id']}` |")
    return L


def _num(v: Any) -> str:
    try:
        return "—" if v is None or not math.isfinite(float(v)) else f"{float(v):.4g}"
    except (TypeError, ValueError):
        return str(v)
