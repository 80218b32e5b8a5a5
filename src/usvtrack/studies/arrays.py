"""A study's cases as rows of one array, run without building a Scenario per case.

The slow part of a study of short runs is not the simulation but building each case: a
validated Scenario, its kernel arguments, its layout (about 0.3 ms a case). Most studies vary
numbers that the kernels take as they are (``disturbance.k_d`` is ``pd[0]``, ``initial.x`` is
``eta_nu0[0]``). :class:`ArrayCases` finds, once per process, where each varied field lands in the
base case's flattened arguments (:mod:`usvtrack.sim.flat`) by probing: the field set alone to
two values drawn by the study must change exactly those positions, to exactly that value, and
nothing else (no derived copy such as ``1/m11``, no change of structure). Then a chunk of cases
is the base row repeated with the drawn values written in, run by one compiled call
(:func:`usvtrack.sim.batch.run_rows`).

What stays per case in Python: the draws (each case keeps its own seed, so that a case can be
rebuilt alone), the range check of each drawn value, and the stored row. A completed case's
summary is computed against the base scenario, which is exact: with only numeric fields
varied, nothing in a completed run's summary but the kernel's numbers depends on the case. A
case that did not complete is built in full for its diagnosis. One case in every
:data:`SPOT_EVERY` is also built in full and its row compared with the array's; any difference
(or a field that is not a plain copy) sends the study down the per-case path, which gives
the same rows case by case.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ..core.params import ConfigError, check_number
from ..core.status import OK
from ..sim.batch import BLOCK_MIN_SAMPLES, run_rows
from ..sim.compose import loop_module
from ..sim.flat import scenario_group, scenario_row
from ..sim.layout import I_STATUS
from ..sim.metrics import may_chatter
from ..sim.result import summary_from_kernel
from .study import Study

__all__ = ["ArrayCases", "SPOT_EVERY", "may_chatter"]

#: one case in this many is also built in full and checked against its array row
SPOT_EVERY = 64
_NUMERIC = ("values", "linspace", "logspace", "uniform", "normal", "loguniform", "choice")


class ArrayCases:
    """The cases of one study as array rows (see the module docstring); :meth:`of` gives
    None for a study this path does not serve."""

    def __init__(self, study: Study, base_args: tuple, row: list[float],
                 positions: dict[str, list[int]]) -> None:
        self.study = study
        self.base = study.base
        self.proto = base_args
        self.row = np.array(row, dtype=np.float64)
        self.positions = positions
        self.module = loop_module(study.base)
        self.meta = {path: self._meta(path) for path in positions}
        #: set by a failed spot check: the rest of the study goes case by case
        self.disabled = False
        #: the vectorised block for every chunk when the whole study holds enough samples to
        #: pay for its compilation (a chunk alone rarely does: BLOCK_MIN_SAMPLES)
        self.block = study.n_cases * (study.base.simulation.n_steps + 1) >= BLOCK_MIN_SAMPLES

    def _meta(self, path: str) -> dict[str, Any]:
        attr, key, _ = self.base._locate(path, 0.0)
        return type(getattr(self.base, attr)).field_meta(key)

    @classmethod
    def of(cls, study: Study) -> ArrayCases | None:
        """The array form of ``study``'s cases, or None if an entry is not a number copied
        as it is into the kernel arguments (options, strings, derived parameters)."""
        if not study.vary or any(v.kind not in _NUMERIC + ("polar",) for v in study.vary):
            return None
        base = study.base
        try:
            base_args, key, row = scenario_group(base)
            probes = _probe_values(study)
            positions = {path: _positions(base, path, vals, row, key)
                         for path, vals in probes.items()}
        except Exception:  # a value the probe cannot set, a component that raises: per case
            return None
        if any(p is None for p in positions.values()):
            return None
        return cls(study, base_args, row, positions)

    def changes(self, k: int) -> tuple[list[tuple[str, Any]], dict[str, Any]]:
        """Case ``k``'s dotted-path changes and stored values (as the per-case path makes
        them)."""
        changes: list[tuple[str, Any]] = []
        values: dict[str, Any] = {}
        for v, val in zip(self.study.vary, self.study.draws(k), strict=True):
            c, vals = self.study._changes(v, val)
            changes += c
            values.update(vals)
        return changes, values

    def rows(self, indices: list[int], run_one) -> list[dict[str, Any]] | None:
        """The store rows of cases ``indices`` (``run_one(k)`` gives the per-case row of a
        case this path leaves to it: a drawn value out of its range); None if a spot check
        failed, in this chunk or an earlier one (the caller then runs the cases one by
        one)."""
        if self.disabled:
            return None
        t0 = time.perf_counter()
        P = np.tile(self.row, (len(indices), 1))
        values, own = [], {}
        for i, k in enumerate(indices):
            changes, vals = self.changes(k)
            values.append(vals)
            try:
                for path, x in changes:
                    P[i, self.positions[path]] = float(check_number(path, x, self.meta[path]))
            except ConfigError:
                own[i] = k  # the per-case path records it (status error, its message)
        if any(k % SPOT_EVERY == 0 and i not in own and not self._spot(k, P[i])
               for i, k in enumerate(indices)):
            self.disabled = True
            return None
        try:
            info, last_sig, chat, layout = run_rows(self.module, self.proto, P, self.base,
                                                    block=self.block)
        except Exception:  # a component that raises: its cases are recorded one by one
            return None
        wall = (time.perf_counter() - t0) / max(len(indices), 1)
        from .sweep import METRICS

        quiet = ~may_chatter(chat)
        out = []
        for i, k in enumerate(indices):
            if i in own:
                out.append(run_one(k))
                continue
            ok = info[i, I_STATUS] == OK
            cfg = self.base if ok else self.study.case(k)[0]
            # a completed run whose last windows cannot hold a chattering warning: the chatter
            # block is not stored, so its accounts need not be summarised
            s = summary_from_kernel(cfg, info[i], last_sig[i], layout,
                                    None if ok and quiet[i] else chat[i])
            out.append({"case_id": self.study.case_id(k), "idx": k,
                        "seed": f"{self.study.seed}/{k}", **values[i],
                        **{m: s[m] for m in METRICS}, "wall_s": wall})
        return out

    def _spot(self, k: int, row: np.ndarray) -> bool:
        """True if case ``k`` built in full has exactly the array row ``row``."""
        return bool(np.array_equal(np.array(scenario_row(self.study.case(k)[0])[1]), row,
                                   equal_nan=True))


def _probe_values(study: Study) -> dict[str, list[float]]:
    """Two distinct values of every dotted path the study sets, from its first cases."""
    seen: dict[str, list[float]] = {}
    for k in range(min(study.n_cases, 64)):
        for v, val in zip(study.vary, study.draws(k), strict=True):
            for path, x in study._changes(v, val)[0]:
                if isinstance(x, bool) or not isinstance(x, (int, float)):
                    raise TypeError(path)
                vals = seen.setdefault(path, [])
                if float(x) not in vals and len(vals) < 2:
                    vals.append(float(x))
    return seen


def _positions(base: Any, path: str, vals: list[float], row: list[float], key: tuple
               ) -> list[int] | None:
    """Where ``path`` lands in the flattened arguments, or None unless setting it to each of
    ``vals`` changes the same positions to exactly that value and nothing else (a value equal
    to the base's changes nothing and tells nothing; a field that no value moves is refused)."""
    ref = np.array(row)
    found: list[int] | None = None
    for x in vals:
        s = base.set(path, x)
        _args, k_s, r = scenario_group(s)
        if k_s != key:
            return None
        r = np.array(r)
        changed = np.flatnonzero(r != ref)
        if not changed.size:  # x is the base's own value
            continue
        if not np.all(r[changed] == x) or (found is not None and changed.tolist() != found):
            return None
        found = changed.tolist()
    return found
