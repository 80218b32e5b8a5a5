"""What a figure draws of a run, computed once from its full record.

A run of the paper preset records 200 001 samples of some 40 signals; its axes are about 800
pixels wide. :class:`RunView` keeps what the figures need: per signal the min/max envelope at the
pixel resolution of the axes it is drawn on (:func:`envelope`), the smallest and largest values
that fix a robust y-range exactly (:func:`percentiles`), the path in the x-y plane and the zoom
windows of the forces. It is a few hundred kB whatever the length of the run, so it travels cheaply
to the processes that draw figures in parallel, and overlays of several runs need no run twice.

No matplotlib here, and no Scenario in a view: :mod:`usvtrack.outputs.plots` draws from these, in
processes that need neither numba nor the configuration classes (``usvtrack paper`` starts its
drawing processes before they are imported). The layouts of the figures are here too, since a
trace is decimated to the pixel width of the axes it is drawn on.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from ..core.component import SI_UNITS

__all__ = ["Layout", "envelope", "Trace", "trace", "tail_length", "percentiles", "Zoom",
           "RunView", "ROBUST_PERCENT", "view", "NEEDS", "SAVE_DPI", "SCALES"]

#: resolution of the saved figures [dpi] (matplotlib's ``savefig.dpi``, set by the plots module)
SAVE_DPI = 130.0
#: scale of the figure sizes by style (``figure_options``)
SCALES = {"default": 1.0, "paper": 0.5}

#: the robust y-range of a time series keeps the samples between these percentiles
ROBUST_PERCENT = (0.2, 99.8)

_EMPTY = np.empty(0)


@dataclass(frozen=True)
class Layout:
    """The grid of axes of a figure: size [in] before the style's scale, rows and columns with
    their ratios, and the subplot margins and gaps (fractions, as ``Figure.subplots_adjust``)."""

    size: tuple[float, float]
    rows: int = 1
    cols: int = 1
    left: float = 0.125
    right: float = 0.9
    bottom: float = 0.11
    top: float = 0.88
    wspace: float = 0.2
    hspace: float = 0.2
    widths: tuple[float, ...] | None = None
    heights: tuple[float, ...] | None = None
    sharex: bool = False

    def columns(self, col: int = 0, *, scale: float = 1.0, dpi: float = 100.0) -> int:
        """Pixel columns of an axes in column ``col`` of the saved figure (matplotlib's grid
        arithmetic, ``GridSpec.get_grid_positions``)."""
        widths = self.widths or (1.0,) * self.cols
        cell = (self.right - self.left) / (self.cols + self.wspace * (self.cols - 1))
        frac = widths[col] * cell * self.cols / sum(widths)
        return max(1, math.ceil(frac * self.size[0] * scale * dpi))


def envelope(t: np.ndarray, y: np.ndarray, buckets: int = 2500) -> tuple[np.ndarray, np.ndarray]:
    """Min/max decimation for drawing: per bucket of consecutive samples keep its smallest and
    its largest sample, in time order, plus the first and the last sample.

    With ``buckets`` the pixel columns of the axes, every bucket spans at most one column, so
    every spike of ``y`` is drawn as the full signal would draw it while costing at most
    ``2·buckets + 2`` points. Shorter series are returned as they are.
    """
    n = t.size
    if n <= 2 * buckets + 2:
        return t, y
    m = -(-n // buckets)  # samples per bucket
    nb = -(-n // m)  # buckets needed, <= buckets
    yp = np.concatenate([y, np.full(nb * m - n, y[-1])]).reshape(nb, m)
    base = np.arange(nb) * m
    i_lo = np.minimum(base + np.argmin(yp, axis=1), n - 1)
    i_hi = np.minimum(base + np.argmax(yp, axis=1), n - 1)
    idx = np.empty(2 * nb + 2, dtype=np.int64)
    idx[0] = 0
    idx[1:-1:2] = np.minimum(i_lo, i_hi)
    idx[2:-1:2] = np.maximum(i_lo, i_hi)
    idx[-1] = n - 1
    return t[idx], y[idx]


@dataclass(frozen=True)
class Trace:
    """One signal of one run as figures draw it.

    Attributes
    ----------
    t, y : ndarray
        Its :func:`envelope`.
    n : int
        Samples of the full signal.
    low, high : ndarray
        Its smallest and largest values, sorted (empty unless asked for): enough of them for
        :func:`percentiles` of this signal and of overlays with other runs.
    """

    t: np.ndarray
    y: np.ndarray
    n: int
    low: np.ndarray = field(default_factory=lambda: _EMPTY)
    high: np.ndarray = field(default_factory=lambda: _EMPTY)


def tail_length(rows: int, percent: float = ROBUST_PERCENT[0]) -> int:
    """How many of the smallest (and largest) values :func:`percentiles` needs at ``percent``
    (and ``100 - percent``) of a union of at most ``rows`` samples."""
    return int(max(rows - 1, 0) * percent / 100.0) + 3


def trace(t: np.ndarray, y: np.ndarray, columns: int, tail: int = 0) -> Trace:
    """The :class:`Trace` of signal ``y`` drawn on an axes ``columns`` pixels wide, keeping
    ``tail`` of its smallest and largest values."""
    te, ye = envelope(t, y, columns)
    n = y.size
    k = min(tail, n)
    if k == 0:
        return Trace(te, ye, n)
    if 2 * k >= n:
        s = np.sort(y)
        return Trace(te, ye, n, s[:k], s[n - k:])
    p = np.partition(y, (k - 1, n - k))
    return Trace(te, ye, n, np.sort(p[:k]), np.sort(p[n - k:]))


def _order_stat(low: np.ndarray, high: np.ndarray, n: int, reach: int, k: int) -> float:
    """The ``k``-th smallest of ``n`` samples (0-based) from the merged tails."""
    if k < reach:
        return low[k]
    j = n - 1 - k
    if j < reach:
        return high[high.size - 1 - j]
    raise ValueError(f"rank {k} of {n} samples is beyond the kept tails ({reach} values)")


def percentiles(traces: Sequence[Trace], ps: Sequence[float]) -> list[float]:
    """``np.percentile`` (linear) of the full signals of ``traces`` taken together, exactly,
    from their tails; NaN if a signal holds NaN."""
    n = sum(tr.n for tr in traces)
    if any(tr.high.size and np.isnan(tr.high[-1]) for tr in traces):
        return [math.nan] * len(ps)
    low = np.sort(np.concatenate([tr.low for tr in traces]))
    high = np.sort(np.concatenate([tr.high for tr in traces]))
    # below rank `reach` from either end the merged tails hold the union's order statistics
    reach = min((tr.low.size for tr in traces if tr.low.size < tr.n), default=n)
    out = []
    for p in ps:
        vi = (n - 1) * float(np.true_divide(p, 100))  # as np.percentile
        k = math.floor(vi)
        a = _order_stat(low, high, n, reach, k)
        b = _order_stat(low, high, n, reach, min(k + 1, n - 1))
        out.append(float(np.quantile(np.array([a, b]), vi - k)))  # numpy's own interpolation
    return out


@dataclass(frozen=True)
class Zoom:
    """A quantized channel for Figure 8: the command and the sent value over the run and in a
    window where steps show, and the y-range of the command (1-99 %, padded)."""

    raw: Trace
    sent: Trace
    window: tuple[float, float]
    raw_zoom: Trace
    sent_zoom: Trace
    ylim: tuple[float, float] | None


@dataclass(frozen=True)
class RunView:
    """What the figures draw of one run (see the module docstring).

    Attributes
    ----------
    name : str
        The run's name (its configuration's).
    status : str
        Its status.
    t_end : float
        When it ended [s] (the summary's ``t_end``).
    t_last : float
        Time of its last recorded row (0 for an empty record).
    rows : int
        Recorded rows.
    names : frozenset of str
        The signals the run records (the figures it can have).
    traces : mapping
        Signal name -> :class:`Trace`.
    path : mapping
        ``x``, ``y``, ``x_d``, ``y_d`` every 10th row and ``x_end``, ``y_end`` (the last row),
        where a trajectory figure is wanted.
    zooms : mapping
        Command name (``tau_u``, ``tau_r``) -> :class:`Zoom`.
    target : bool
        Whether its reference is the paper's virtual target (the trajectory's legend).
    bound : Trace or None
        The prescribed bound ``b1(t)`` of its configuration at 2001 times over ``[0, T]`` of
        the runs it is drawn with (where ``R_e`` is drawn).
    """

    name: str
    status: str
    t_end: float
    t_last: float
    rows: int
    names: frozenset[str]
    traces: Mapping[str, Trace] = field(default_factory=dict)
    path: Mapping[str, np.ndarray] = field(default_factory=dict)
    zooms: Mapping[str, Zoom] = field(default_factory=dict)
    target: bool = True
    bound: Trace | None = None
    #: the vessel model's units by quantity (:meth:`usvtrack.Vessel.unit`), for the labels
    units: Mapping[str, str] = field(default_factory=lambda: dict(SI_UNITS))
    #: one sentence on the model's units (empty for SI), for a caption
    units_note: str = ""
    #: R_e stayed below b1 at every sample (the summary's ``bound_kept``)
    bound_kept: bool = True

    def unit(self, quantity: str) -> str:
        """The unit of ``quantity`` in this run's vessel model."""
        return self.units.get(quantity, SI_UNITS.get(quantity, "-"))

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def label(self) -> str:
        """Legend label: the run's name, and how and when it ended if it failed."""
        name = self.name
        if self.ok:
            return name if self.bound_kept else f"{name} (ok, bound not kept)"
        return f"{name} ({self.status} at {self.t_end:.1f} s)"

    def __contains__(self, name: str) -> bool:
        return name in self.names

    def only(self, traces: Sequence[str] = (), path: bool = False,
             zooms: bool = False) -> RunView:
        """A copy holding only the named traces (and the bound with ``R_e``), and the path and
        zooms if asked for."""
        return replace(self, traces={k: self.traces[k] for k in traces if k in self.traces},
                       path=self.path if path else {}, zooms=self.zooms if zooms else {},
                       bound=self.bound if "R_e" in traces else None)


# ----------------------------------------------------------------------------------------------
# the layouts of the figures, and what they need of a run
# ----------------------------------------------------------------------------------------------
TRAJECTORY = Layout((6.4, 5.6), left=0.12, right=0.97, bottom=0.09, top=0.93)
ERRORS3 = Layout((7.2, 8.0), rows=3, left=0.11, right=0.97, bottom=0.07, top=0.95, hspace=0.12,
                 heights=(1.2, 1.0, 1.0), sharex=True)
ERRORS2 = Layout((7.2, 5.6), rows=2, left=0.11, right=0.97, bottom=0.07, top=0.95, hspace=0.12,
                 sharex=True)
TWO_PANEL = Layout((7.2, 5.6), rows=2, left=0.13, right=0.97, bottom=0.09, top=0.93,
                   hspace=0.12, sharex=True)
FORCES = Layout((10.0, 6.4), rows=2, cols=2, left=0.08, right=0.98, bottom=0.08, top=0.93,
                wspace=0.22, hspace=0.3, widths=(2.0, 1.0))
OVERLAY = Layout((7.2, 3.6), left=0.12, right=0.98, bottom=0.14, top=0.95)

#: two-panel figures: (top signal, its label), (bottom signal, its label), title
PANELS = {
    "fig4_velocity_errors": (("u_e", "u_e [m/s]"), ("r_e", "r_e [rad/s]"),
                             "Velocity tracking errors (surge, yaw)"),
    **{stem: ((a, a + " [-]"), (b, b + " [-]"), f"Adaptive estimates {a}, {b}")
       for stem, a, b in (("fig5_lambda_hat", "lambda1_hat", "lambda2_hat"),
                          ("fig6_D_hat", "D1_hat", "D2_hat"),
                          ("fig7_beta_hat", "beta1_hat", "beta2_hat"))},
}
#: the quantized channels of Figure 8: (command, sent value, the quantity)
CHANNELS = (("tau_u", "Q_tau_u", "force"), ("tau_r", "Q_tau_r", "moment"))


#: file stem -> the signals the figure needs; a figure whose signals a run does not record (a
#: controller without λ̂ has no Figure 5) is skipped, not faked
NEEDS = {
    "fig2_trajectory": ("x", "y", "x_d", "y_d"),
    "fig3_position_errors": ("R_e",),
    "fig4_velocity_errors": ("u_e", "r_e"),
    "fig5_lambda_hat": ("lambda1_hat", "lambda2_hat"),
    "fig6_D_hat": ("D1_hat", "D2_hat"),
    "fig7_beta_hat": ("beta1_hat", "beta2_hat"),
    "fig8_forces": ("tau_u", "tau_r", "Q_tau_u", "Q_tau_r"),
}
#: samples of the drawn bound b1(t)
BOUND_SAMPLES = 2001


def _signals(stem: str, result, px) -> list[tuple[str, int, bool]]:
    """(signal, pixel columns of its axes, robust y-range) of the time series of ``stem``."""
    if stem == "fig3_position_errors":
        return [(n, px(ERRORS3), False) for n in ("R_e", "psi_e") if n in result]
    if stem in PANELS:
        return [(n, px(TWO_PANEL), True) for n, _label in PANELS[stem][:2]]
    return []


def view(result, stems: Sequence[str] | None = None, *, overlay_rows: int | None = None,
         signals: Sequence[str] = (), horizon: float | None = None, dpi: float = SAVE_DPI,
         scale: float = 1.0) -> RunView:
    """What the figures ``stems`` (default: every figure the run has the signals for) and the
    overlays of ``signals`` draw of ``result`` (a :class:`~usvtrack.Result`), saved at ``dpi``
    with sizes scaled by ``scale``.

    ``overlay_rows`` bounds the rows of all the runs it may be overlaid with, itself included
    (robust y-ranges of overlays are then exact); default: its own rows. ``horizon``: the
    longest horizon of those runs, over which the bound is drawn (default: its own).
    """
    stems = [s for s in (NEEDS if stems is None else stems)
             if all(n in result for n in NEEDS[s])]

    def px(layout: Layout, col: int = 0) -> int:
        return layout.columns(col, scale=scale, dpi=dpi)

    want: dict[str, tuple[int, bool]] = {}
    pairs = [p for s in stems for p in _signals(s, result, px)]
    pairs += [(n, px(OVERLAY), n != "R_e") for n in signals]
    for name, cols, robust in pairs:
        c0, r0 = want.get(name, (0, False))
        want[name] = (max(c0, cols), r0 or robust)
    tail = tail_length(max(overlay_rows or 0, len(result)), ROBUST_PERCENT[0])
    traces = {n: trace(result.t, result[n], c, tail if robust else 0)
              for n, (c, robust) in want.items()}
    cfg = result.config
    return RunView(
        cfg.name, result.status, float(result.summary["t_end"]),
        float(result.t[-1]) if len(result) else 0.0, len(result), frozenset(result.names),
        traces, _path(result) if "fig2_trajectory" in stems else {},
        {raw: _zoom(result, raw, q, px) for raw, q, _u in CHANNELS}
        if "fig8_forces" in stems else {},
        target=cfg.component_name("reference") == "target",
        bound=_bound(cfg, horizon) if "R_e" in traces else None,
        units={q: cfg.component("vessel").unit(q) for q in SI_UNITS},
        units_note=cfg.component("vessel").units_note(),
        bound_kept=bool(result.summary.get("bound_kept", True)))


def _bound(cfg, horizon: float | None) -> Trace:
    """``b1(t)`` of ``cfg`` at :data:`BOUND_SAMPLES` times over ``[0, horizon]``."""
    from ..control.funnel import b1  # a Result exists: the numerics are loaded already

    tt = np.linspace(0.0, cfg.simulation.T if horizon is None else horizon, BOUND_SAMPLES)
    return Trace(tt, b1(tt, cfg.performance), tt.size)


def _path(r) -> dict[str, np.ndarray]:
    out = {n: np.ascontiguousarray(r[n][::10]) for n in ("x", "y", "x_d", "y_d")}
    out.update(x_end=r["x"][-1:].copy(), y_end=r["y"][-1:].copy())
    return out


def _zoom_window(t: np.ndarray, q: np.ndarray, steps: int = 12) -> tuple[float, float]:
    """A window from mid-run that holds about ``steps`` changes of the sent value."""
    if t.size < 2:
        return 0.0, 1.0
    mid = np.searchsorted(t, 0.5 * t[-1])
    ch = np.flatnonzero(q[mid + 1:] != q[mid:-1]) + mid + 1
    if ch.size < 2:
        return float(t[mid]), float(min(t[-1], t[mid] + 4.0))
    a = max(mid, ch[0] - 1)
    b = ch[min(steps, ch.size - 1)]
    pad = max(1, (b - a) // 10)
    return float(t[max(0, a - pad)]), float(t[min(t.size - 1, b + pad)])


def _zoom(r, raw: str, q: str, px) -> Zoom:
    z0, z1 = _zoom_window(r.t, r[q])
    m = (r.t >= z0) & (r.t <= z1)
    ylim = None
    if len(r):
        lo, hi = np.percentile(r[raw], [1, 99])
        pad = 0.25 * (hi - lo + 1e-12)
        ylim = (float(lo - pad), float(hi + pad))
    main, zoom = px(FORCES, 0), px(FORCES, 1)
    return Zoom(trace(r.t, r[raw], main), trace(r.t, r[q], main), (z0, z1),
                trace(r.t[m], r[raw][m], zoom), trace(r.t[m], r[q][m], zoom), ylim)
