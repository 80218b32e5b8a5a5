"""The simulation side of ``usvtrack paper``: the runs, their files and what the report and the
figures need of them.

:func:`simulations` runs in a child process of its own (see
:class:`usvtrack.outputs.report._Paper`). Importing this module loads nothing of the numerics;
the child imports them when it starts, while the command's own process imports matplotlib, so
that neither waits for the other. What the child sends back — :class:`RunRecord` and
:class:`~usvtrack.outputs.figdata.RunView` — holds numbers, strings and arrays only: the
process that writes the report and the processes that draw need no Scenario class, hence no
numba.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = ["RunRecord", "simulations", "SCENARIOS", "VARIANTS"]

SCENARIOS = ("I", "II", "III", "IV")
VARIANTS = ("hlq", "none")


@dataclass(frozen=True)
class RunRecord:
    """What the report needs of one run: its name and description, its quantizer, its time
    settings, summary and measured mechanism."""

    name: str
    description: str
    #: the quantizer of the surge channel (``hlq``, ``none``, ...)
    quantizer: str
    #: horizon, control period [s], and every how many samples the record keeps
    T: float
    Ts: float
    log_every: int
    summary: dict[str, Any]
    mechanism: dict[str, Any] | None
    #: min over 10 s <= t <= t_end - 2 s of the surge force that holds speed
    min_required_thrust: float | None = None
    #: signals at t = 100 s and at the last sample (the yaw channel's slow drift)
    drift: dict[str, tuple[float, float]] | None = None

    @property
    def ok(self) -> bool:
        return self.summary["status"] == "ok"

    @property
    def status(self) -> str:
        return self.summary["status"]

    @property
    def message(self) -> str:
        return self.summary["message"]


def _record(cfg, r) -> RunRecord:
    """What the report needs of a finished run of ``cfg`` (from its full record)."""
    import numpy as np

    from ..sim.metrics import failure_mechanism, required_surge_thrust

    window = (r.t >= 10.0) & (r.t <= r.summary["t_end"] - 2.0)  # before any final blow-up
    req = required_surge_thrust(r)[window]
    drift = None
    if r.ok and all(n in r for n in ("r_e", "lambda2_hat", "psi_e")) and r.t[-1] > 100.0:
        i = int(np.searchsorted(r.t, 100.0))
        drift = {n: (float(r[n][i]), float(r[n][-1])) for n in ("r_e", "lambda2_hat", "psi_e")}
    sim = cfg.simulation
    return RunRecord(cfg.name, cfg.description, cfg.quantizer_u.kind, sim.T, sim.Ts,
                     sim.log_every, r.summary, failure_mechanism(r),
                     float(req.min()) if req.size else None, drift)


def simulations(out: Path, log_every: int, csv_every: int, figures: bool, dpi: float,
                scale: float) -> Iterator[tuple[str, RunRecord | None, Any, dict[str, float]]]:
    """In the simulation process: the eight runs, then the diagnostic variants of the failing
    HLQ runs, one after the other. Yields ``(kind, record, view, CPU seconds)`` as each
    simulation ends, before its files are written (``view``: what its figures are drawn from
    at ``dpi`` and ``scale``, see :func:`usvtrack.outputs.figdata.view`, or None), then
    ``("files", None, None, seconds)``.
    """
    from ..config import paper_scenario

    cfgs = [paper_scenario(sc, quantizer=q) for sc in SCENARIOS for q in VARIANTS]
    # of an overlay, at most: robust ranges exact; the bound over its longest horizon
    rows = {q: sum(c.simulation.n_steps + 1 for c in cfgs if c.quantizer_u.kind == q)
            for q in VARIANTS}
    horizon = {q: max(c.simulation.T for c in cfgs if c.quantizer_u.kind == q) for q in VARIANTS}
    csv = 0.0
    failing = []
    for c in cfgs:
        q = c.quantizer_u.kind
        record, v, r, times = _simulate(c, log_every, (rows[q], horizon[q], dpi, scale)
                                        if figures else None)
        yield "run", record, v, times
        csv += _write_files(r, out / c.name, csv_every)
        if q == VARIANTS[0] and not record.ok:
            failing.append(c.name.split("-")[1])
    for d in [d for sc in failing for d in _diagnostic_variants(sc)]:
        record, _v, r, times = _simulate(d, log_every, None)
        yield "diagnostic", record, None, times
        csv += _write_files(r, out / "diagnostics" / d.name, csv_every)
    yield "files", None, None, {"CSV": csv}


def _simulate(cfg, log_every: int, view_of: tuple[int, float, float, float] | None):
    """Simulate one run: its record, its view (``view_of``: overlay rows, horizon, dpi and
    scale, or None for no view), its Result, CPU seconds."""
    from ..sim.simulate import simulate
    from .figdata import view

    t0 = time.process_time()
    r = simulate(cfg, log_every=log_every)
    record = _record(cfg, r)
    t1 = time.process_time()
    v = None
    if view_of is not None:
        rows, horizon, dpi, scale = view_of
        v = view(r, overlay_rows=rows, horizon=horizon, dpi=dpi, scale=scale)
    return record, v, r, {"simulation": t1 - t0, "figures": time.process_time() - t1}


def _write_files(r, out: Path, csv_every: int) -> float:
    """Write the files of a run into ``out`` (where its figures may already be); CPU seconds."""
    t0 = time.process_time()
    out.mkdir(parents=True, exist_ok=True)
    r.write(out, every=csv_every, format="csv")
    return time.process_time() - t0


def _diagnostic_variants(sc: str) -> list:
    """The variants of a failing scenario that isolate its mechanism: λ̂₁ held, no
    disturbance."""
    from ..config import paper_scenario

    base = paper_scenario(sc)
    out = []
    for label, cfg in (
        ("lambda1-held", base.replace(controller=base.controller.replace(c5=0.0))),
        ("no-disturbance", base.replace(disturbance=base.disturbance.replace(k_d=0.0))),
    ):
        out.append(cfg.replace(name=f"{base.name}-{label}",
                               description=f"diagnostic variant of {base.name}: {label}"))
    return out
