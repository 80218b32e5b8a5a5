"""Figures matching the paper's Figures 2–8. Plots consume :class:`~usvtrack.Result` objects, or
the :class:`~usvtrack.outputs.figdata.RunView` of one (:func:`view`): what the figures draw of a
run, computed once, small enough to hand to the processes that draw in parallel.

Each ``plot_*`` function draws onto a new figure and returns it; :func:`save_figures` writes the
full set for one run, :func:`save_overview` the four-scenario overlays of the paper report and
:func:`save_views` either from views. Time series are drawn as their min/max envelope at the pixel
width of their axes (every spike stays visible). The ``save_*`` functions draw each figure once,
on a figure of its layout that is reused from one figure to the next (cleared to the state of a
new one: the file is the same), and write PNG files straight from the rendered pixels.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.ticker import AutoLocator, MaxNLocator  # noqa: E402

from ..core.params import ConfigError  # noqa: E402
from ..sim.result import Result  # noqa: E402
from . import figdata  # noqa: E402
from .figdata import CHANNELS as _CHANNELS  # noqa: E402
from .figdata import ERRORS2 as _ERRORS2  # noqa: E402
from .figdata import ERRORS3 as _ERRORS3  # noqa: E402
from .figdata import FORCES as _FORCES  # noqa: E402
from .figdata import OVERLAY as _OVERLAY  # noqa: E402
from .figdata import PANELS as _PANELS  # noqa: E402
from .figdata import (  # noqa: E402, F401  (envelope: re-exported)
    ROBUST_PERCENT,
    Layout,
    RunView,
    Trace,
    Zoom,
    envelope,
    percentiles,
    tail_length,
    trace,
)
from .figdata import TRAJECTORY as _TRAJECTORY  # noqa: E402
from .figdata import TWO_PANEL as _TWO_PANEL  # noqa: E402

__all__ = ["plot_trajectory", "plot_position_errors", "plot_velocity_errors", "plot_estimates",
           "plot_forces", "save_figures", "save_overview", "save_views", "view", "for_figure",
           "figures_for", "stems_for", "png_bytes", "warm_up", "release_kept", "FIGURES",
           "figure_options", "ext"]

plt.rcParams.update({
    "figure.dpi": 110,
    "savefig.dpi": figdata.SAVE_DPI,
    "axes.grid": True,
    "grid.alpha": 0.3,
})
_DEFAULT_STYLE = {"font.family": "sans-serif", "font.size": 10, "axes.titlesize": 10,
                  "axes.labelsize": 10, "legend.fontsize": 9, "xtick.labelsize": 9,
                  "ytick.labelsize": 9, "lines.linewidth": 1.2, "axes.linewidth": 0.8,
                  "grid.linewidth": 0.8, "savefig.bbox": None,
                  # titles at a fixed height above the axes: no axes has decorations on top,
                  # and the automatic placement measures every tick label to find that out
                  "axes.titley": 1.0,
                  # glyphs from their outlines, without FreeType's autohinter: the same look at
                  # 130 dpi, a tenth of a figure's drawing time less (measured)
                  "text.hinting": "no_hinting"}
plt.rcParams.update(_DEFAULT_STYLE)

_COLORS = ("tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange", "tab:brown")
#: line styles of overlaid runs, with the colours: a curve drawn over another leaves gaps
_STYLES = ("-", "--", ":", "-.", (0, (3, 1)), (0, (8, 3)))


def _style(i: int) -> dict[str, Any]:
    """Colour, line style, width and draw order of the ``i``-th overlaid run: the first is
    drawn widest and lowest, each later one narrower, dashed and on top, so that curves that
    coincide (paper-I under paper-III) stay visible."""
    return {"color": _COLORS[i % len(_COLORS)], "ls": _STYLES[i % len(_STYLES)],
            "lw": max(0.8, 2.2 - 0.4 * i), "zorder": 2 + i}

#: the file format of every figure written, and the scale of the figure sizes
_OPTIONS = {"format": "png", "style": "default", "scale": 1.0}
FORMATS = ("png", "pdf", "svg")
STYLES = ("default", "paper")
_PAPER_STYLE = {"font.family": "serif", "font.serif": ["DejaVu Serif"], "font.size": 7,
                "axes.titlesize": 7, "axes.labelsize": 7, "legend.fontsize": 6,
                "xtick.labelsize": 6, "ytick.labelsize": 6, "lines.linewidth": 0.8,
                "axes.linewidth": 0.5, "grid.linewidth": 0.4, "savefig.bbox": "tight",
                "pdf.fonttype": 42, "svg.fonttype": "none"}


def figure_options(format: str = "png", style: str = "default") -> None:
    """Set the format (``png``, ``pdf``, ``svg``) and style of the figures written from now on.

    ``style="paper"``: vector-friendly serif fonts at 7 pt and figures scaled to a journal's
    column (a width of about 3.5 in for the single-panel figures); use it with ``pdf`` or
    ``svg``.
    """
    if format not in FORMATS:
        raise ConfigError("--format", format, f"must be one of {', '.join(FORMATS)}")
    if style not in STYLES:
        raise ConfigError("--style", style, f"must be one of {', '.join(STYLES)}")
    _OPTIONS["format"] = format
    _OPTIONS["style"] = style
    _OPTIONS["scale"] = figdata.SCALES[style]
    plt.rcParams.update(_PAPER_STYLE if style == "paper" else _DEFAULT_STYLE)


def ext() -> str:
    """The file extension of the figures (``png`` unless :func:`figure_options` said else)."""
    return _OPTIONS["format"]


def _fs(w: float, h: float) -> tuple[float, float]:
    return w * _OPTIONS["scale"], h * _OPTIONS["scale"]


def _save_dpi() -> float:
    dpi = plt.rcParams["savefig.dpi"]
    return float(plt.rcParams["figure.dpi"] if dpi == "figure" else dpi)


# ----------------------------------------------------------------------------------------------
# layouts, and what the figures need of a run
# ----------------------------------------------------------------------------------------------
def view(result: Result, stems: Sequence[str] | None = None, *, overlay_rows: int | None = None,
         signals: Sequence[str] = (), horizon: float | None = None) -> RunView:
    """:func:`usvtrack.outputs.figdata.view` at the resolution and scale of the figures this
    module writes (:func:`figure_options`)."""
    return figdata.view(result, stems, overlay_rows=overlay_rows, signals=signals,
                        horizon=horizon, dpi=_save_dpi(), scale=_OPTIONS["scale"])


def for_figure(v: RunView, stem: str) -> RunView:
    """``v`` trimmed to what the figure ``stem`` draws (what a drawing task is sent)."""
    if stem == "fig2_trajectory":
        return v.only(path=True)
    if stem == "fig8_forces":
        return v.only(zooms=True)
    names = ("R_e", "psi_e") if stem == "fig3_position_errors" else \
        tuple(n for n, _label in _PANELS[stem][:2])
    return v.only(names)


def _views(results, stems: Sequence[str], signals: Sequence[str] = ()) -> list[RunView]:
    """Views of ``results`` (Results or views, one or several) for the figures ``stems``."""
    items = [results] if isinstance(results, (Result, RunView)) else list(results)
    rows = sum(len(r) if isinstance(r, Result) else r.rows for r in items)
    horizon = max((r.config.simulation.T for r in items if isinstance(r, Result)), default=None)
    return [r if isinstance(r, RunView) else
            view(r, stems, overlay_rows=rows, signals=signals, horizon=horizon) for r in items]


# ----------------------------------------------------------------------------------------------
# drawing
# ----------------------------------------------------------------------------------------------
def _plot(ax, tr: Trace, *args, **kw):
    return ax.plot(tr.t, tr.y, *args, **kw)


def _mark_end(ax, v: RunView, color) -> None:
    if not v.ok:
        ax.axvline(v.t_end, color=color, ls=":", lw=1)


def _draw_trajectory(axes: list, views: list[RunView]) -> None:
    """Figure 2: the vessel's path in the x–y plane with the virtual target's (or the
    reference's)."""
    ax = axes[0]
    longest = max(views, key=lambda v: v.t_last)
    for i, v in enumerate(views):
        st = _style(i)
        c = st["color"]
        p = v.path
        ax.plot(p["x"], p["y"], label=v.label, **st)
        ax.plot(p["x"][:1], p["y"][:1], "o", color=c, ms=5)
        if not v.ok and v.rows:
            ax.plot(p["x_end"], p["y_end"], "x", color=c, ms=8, mew=2)
    target = longest.target
    ax.plot(longest.path["x_d"], longest.path["y_d"], color="k", ls=(0, (4, 3)), lw=1.4,
            label="virtual target" if target else "reference", zorder=5)
    ax.set_xlabel(f"x [{longest.unit('length')}]")
    ax.set_ylabel(f"y [{longest.unit('length')}]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title("Trajectories in the x-y plane (o start, x end of a failed run)")
    ax.legend(loc="best")


def _draw_position_errors(axes: list, views: list[RunView]) -> None:
    """Figure 3: ``R_e`` — a distance, ``≥ 0`` — under the prescribed bound ``b1(t)`` (one
    upper curve; linear and log scale), and ``ψ_e`` where the controller records it."""
    a1, a2 = axes[0], axes[1]
    a3 = axes[2] if len(axes) > 2 else None
    tt, b = views[0].bound.t, views[0].bound.y  # over the longest horizon of the views
    a1.plot(tt, b, color="k", ls="--", lw=1.2, label="b1(t), the bound on R_e", zorder=20)
    a2.semilogy(tt, b, color="k", ls="--", lw=1.2, label="b1(t)", zorder=20)
    for i, v in enumerate(views):
        st = _style(i)
        tr = v.traces["R_e"]
        _plot(a1, tr, label=v.label, **st)
        a2.semilogy(tr.t, np.maximum(tr.y, 1e-9), **st)
        if a3 is not None:
            _plot(a3, v.traces["psi_e"], **st)
        for ax in axes:
            _mark_end(ax, v, st["color"])
    a1.set_ylim(bottom=0.0)
    length = views[0].unit("length")
    a1.set_ylabel(f"R_e [{length}]")
    a1.set_title("Position error under the prescribed bound")
    a1.legend(loc="upper right")
    a2.set_ylabel(f"R_e [{length}] (log)")
    a2.set_ylim(bottom=1e-6)
    if a3 is not None:
        a3.set_ylabel("psi_e [rad]")
    axes[-1].set_xlabel("t [s]")


def _robust_ylim(ax, traces: Sequence[Trace]) -> bool:
    """Clip the y-range to the 0.2–99.8 % quantiles when a few samples (a blow-up at the end of
    a failed run) would otherwise flatten everything else; returns True if it clipped."""
    traces = [tr for tr in traces if tr.n]
    if sum(tr.n for tr in traces) < 100:
        return False
    lo, hi = percentiles(traces, ROBUST_PERCENT)
    full_lo = float(min(tr.low[0] for tr in traces))
    full_hi = float(max(tr.high[-1] for tr in traces))
    span = hi - lo
    if span <= 0 or (full_hi - full_lo) < 3 * span:
        return False
    ax.set_ylim(lo - 0.15 * span, hi + 0.15 * span)
    return True


def _draw_two_panel(axes: list, views: list[RunView], stem: str) -> None:
    """Figures 4–7: two signals of the runs, one per panel."""
    top, bottom, title = _PANELS[stem]
    clipped = False
    for ax, (name, ylabel) in zip(axes, (top, bottom), strict=True):
        for i, v in enumerate(views):
            st = _style(i)
            _plot(ax, v.traces[name], label=v.label, **st)
            _mark_end(ax, v, st["color"])
        ax.set_ylabel(ylabel)
        ax.legend(loc="upper right")
        clipped |= _robust_ylim(ax, [v.traces[name] for v in views])
    axes[0].set_title(title + (" (y-range: 0.2-99.8 %)" if clipped else ""))
    axes[1].set_xlabel("t [s]")


def _draw_forces(axes: list, views: list[RunView]) -> None:
    """Figure 8: quantized and unquantized force and moment, with a zoom where steps show."""
    v = views[0]
    for row, (raw, _q, quantity) in enumerate(_CHANNELS):
        unit = f"{raw} [{v.unit(quantity)}]"
        ax, az = axes[2 * row], axes[2 * row + 1]
        z = v.zooms[raw]
        z0, z1 = z.window
        _plot(ax, z.raw, color="0.55", lw=1.0, label=f"{raw} (controller)")
        ax.step(z.sent.t, z.sent.y, where="post", color="tab:blue", lw=0.9,
                label=f"Q({raw}) (sent)")
        ax.axvspan(z0, z1, color="tab:orange", alpha=0.25, label="zoom window")
        ax.set_ylabel(unit)
        ax.legend(loc="upper right")
        if z.ylim is not None:
            ax.set_ylim(*z.ylim)
        _plot(az, z.raw_zoom, color="0.55", lw=1.0)
        az.step(z.sent_zoom.t, z.sent_zoom.y, where="post", color="tab:blue", lw=1.1)
        az.set_title(f"zoom {z0:.2f}-{z1:.2f} s", fontsize=9)
    axes[0].set_title(f"{v.name}: commands before and after the quantizer "
                      "(y-range: 1-99 % of tau)", fontsize=10)
    axes[2].set_xlabel("t [s]")
    axes[3].set_xlabel("t [s]")


def _layout_errors(views: Sequence[RunView]) -> Layout:
    return _ERRORS3 if all("psi_e" in v for v in views) else _ERRORS2


def _fixed(layout: Layout) -> Callable[[Sequence[RunView]], Layout]:
    return lambda _views: layout


def _two(stem: str) -> Callable[[list, list[RunView]], None]:
    return lambda axes, views: _draw_two_panel(axes, views, stem)


#: file stem -> (its layout for these views, how it draws them)
_SPECS: dict[str, tuple[Callable[[Sequence[RunView]], Layout],
                        Callable[[list, list[RunView]], None]]] = {
    "fig2_trajectory": (_fixed(_TRAJECTORY), _draw_trajectory),
    "fig3_position_errors": (_layout_errors, _draw_position_errors),
    **{stem: (_fixed(_TWO_PANEL), _two(stem)) for stem in _PANELS},
    "fig8_forces": (_fixed(_FORCES), _draw_forces),
}


def _new(layout: Layout, dpi: float | None = None, pyplot: bool = True):
    """A new figure of ``layout`` and its axes (row by row); with ``pyplot`` False one that
    pyplot does not know (it never shows, and it goes with its last reference)."""
    kw = {}
    if layout.heights:
        kw["height_ratios"] = layout.heights
    if layout.widths:
        kw["width_ratios"] = layout.widths
    if pyplot:
        fig = plt.figure(figsize=_fs(*layout.size), dpi=dpi)
    else:
        fig = Figure(figsize=_fs(*layout.size), dpi=dpi)
        FigureCanvasAgg(fig)
    axes = fig.subplots(layout.rows, layout.cols, sharex=layout.sharex, squeeze=False,
                        gridspec_kw=kw or None)
    fig.subplots_adjust(left=layout.left, right=layout.right, bottom=layout.bottom,
                        top=layout.top, wspace=layout.wspace, hspace=layout.hspace)
    axes = list(axes.ravel())
    _sparse_ticks(axes)
    for ax in axes:
        _measure_tick_labels_once(ax.xaxis)
        _measure_tick_labels_once(ax.yaxis)
    return fig, axes


def _measure_tick_labels_once(axis) -> None:
    """Let ``axis`` measure its tick labels once per drawing instead of twice.

    ``Axis.draw`` measures the labels of the ticks it draws, then places the axis label clear
    of them (``_update_label_position``), which updates the ticks and measures the same labels
    again through ``_get_tick_boxes_siblings``: a tenth of a figure's drawing time (measured).
    Unless the figure aligns the labels of several axes (``Figure.align_labels``), those
    siblings are the axis alone and the second measure equals the first, so it is reused:
    the same boxes, the same pixels (tested).
    """
    cls = type(axis)
    memo: list = []

    def draw(renderer):
        memo.clear()
        memo.append(None)  # drawing: the next measure is kept
        try:
            cls.draw(axis, renderer)
        finally:
            memo.clear()

    def ticklabel_bboxes(ticks, renderer):
        boxes = cls._get_ticklabel_bboxes(axis, ticks, renderer)
        if memo == [None]:
            memo[0] = boxes
        return boxes

    def tick_boxes_siblings(renderer):
        groups = axis.get_figure(root=False)._align_label_groups
        name = axis._get_axis_name()
        alone = name in groups and groups[name].get_siblings(axis.axes) == [axis.axes]
        if memo and memo[0] is not None and alone:
            return list(memo[0][0]), list(memo[0][1])
        return cls._get_tick_boxes_siblings(axis, renderer)

    axis.draw = draw
    axis._get_ticklabel_bboxes = ticklabel_bboxes
    axis._get_tick_boxes_siblings = tick_boxes_siblings


def _reset(axes: list) -> None:
    """Clear reused axes to the state of new ones (ticks, fonts and the renderer are kept)."""
    for ax in axes:
        for artist in [*ax.lines, *ax.patches, *ax.collections, *ax.texts, *ax.images]:
            artist.remove()
        if ax.legend_ is not None:
            ax.legend_.remove()
        ax.set_title("")
        ax.set_xlabel("")
        ax.set_ylabel("")
        ax.set_prop_cycle(None)
        ax.set_aspect("auto", adjustable="box")
        if ax.get_xscale() != "linear":
            ax.set_xscale("linear")
        if ax.get_yscale() != "linear":
            ax.set_yscale("linear")
        ax.relim()
        ax.set_autoscale_on(True)
    _sparse_ticks(axes)  # a scale set back to linear has matplotlib's locator again


#: figures kept by ``save_views(..., keep=True)`` for the life of the process, by layout
_KEPT: dict[tuple, tuple[Any, list]] = {}


def _canvas(canvases: dict, layout: Layout):
    """A figure of ``layout`` at the saved resolution: the one in ``canvases``, cleared, or a new
    one put there."""
    key = (layout, _OPTIONS["scale"], _save_dpi())
    if key in canvases:
        fig, axes = canvases[key]
        _reset(axes)
        return fig, axes
    canvases[key] = _new(layout, dpi=_save_dpi(), pyplot=False)
    return canvases[key]


#: major ticks per axis of the run figures, at most (``MaxNLocator``'s bins + 1)
TICK_BINS = 5


def _sparse_ticks(axes: list) -> None:
    """At most ``TICK_BINS + 1`` major ticks on every linear axis of a run figure.
    Matplotlib's AutoLocator puts up to 9 on a wide axis; each tick costs its label's layout
    and glyphs, a quarter of a figure's drawing time (measured), and 5–6 read as well."""
    for ax in axes:
        for axis in (ax.xaxis, ax.yaxis):
            if type(axis.get_major_locator()) is AutoLocator:
                axis.set_major_locator(MaxNLocator(nbins=TICK_BINS,
                                                   steps=[1, 2, 2.5, 5, 10]))


def _fast_png(fig) -> bool:
    rc = plt.rcParams
    return (ext() == "png" and rc["savefig.bbox"] != "tight" and not rc["savefig.transparent"]
            and rc["savefig.facecolor"] == "auto" and rc["savefig.edgecolor"] == "auto"
            and fig.dpi == _save_dpi())


def _chunk(tag: bytes, data: bytes) -> bytes:
    return (struct.pack(">I", len(data)) + tag + data
            + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF))


def png_bytes(rgb: np.ndarray, dpi: float, software: str = "") -> bytes:
    """An 8-bit RGB PNG of ``rgb`` (rows, columns, 3): rows unfiltered, zlib level 3 (plots are
    mostly flat colour: as small as an adaptive filter at level 6, in a quarter of the time),
    with the resolution and a ``Software`` text chunk."""
    h, w, _ = rgb.shape
    raw = np.zeros((h, 3 * w + 1), dtype=np.uint8)  # filter byte 0 (none) before each row
    raw[:, 1:] = rgb.reshape(h, 3 * w)
    ppm = int(dpi / 0.0254 + 0.5)
    return b"".join((
        b"\x89PNG\r\n\x1a\n",
        _chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)),
        _chunk(b"pHYs", struct.pack(">IIB", ppm, ppm, 1)),
        _chunk(b"tEXt", b"Software\0" + software.encode("latin-1")) if software else b"",
        _chunk(b"IDAT", zlib.compress(raw.tobytes(), 3)),
        _chunk(b"IEND", b"")))


def _write(fig, path: Path) -> None:
    """Save ``fig`` as ``savefig`` would. An opaque PNG is written straight from the rendered
    pixels (:func:`png_bytes`): the same pixels as ``savefig``'s RGBA file, about the same size,
    in a quarter of the encoding time."""
    if _fast_png(fig):
        fig.canvas.draw()
        rgba = np.asarray(fig.canvas.buffer_rgba())
        if (rgba[..., 3] == 255).all():
            path.write_bytes(png_bytes(rgba[..., :3], fig.dpi, "Matplotlib version"
                                       f"{matplotlib.__version__}, https://matplotlib.org/"))
            return
    fig.savefig(path)


def save_views(views: Sequence[RunView], out: str | Path, stems: Sequence[str],
               prefix: str = "", keep: bool = False) -> list[Path]:
    """Write the figures ``stems`` of ``views`` (one run, or several overlaid) into ``out`` as
    ``<prefix><stem>.<ext>``; returns the paths.

    Figures of one layout are drawn on one reused figure (which pyplot does not know). ``keep``
    keeps those figures for the life of the process (a worker that draws many; see
    :func:`release_kept`), else they go at the end.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    canvases = _KEPT if keep else {}
    paths = []
    for stem in stems:
        layout, draw = _SPECS[stem]
        fig, axes = _canvas(canvases, layout(views))
        draw(axes, list(views))
        path = out / f"{prefix}{stem}.{ext()}"
        _write(fig, path)
        paths.append(path)
    return paths


def release_kept() -> None:
    """Drop the figures ``save_views(..., keep=True)`` and :func:`warm_up` kept."""
    _KEPT.clear()


def warm_up() -> None:
    """Draw every layout once on the kept figures (``save_views(..., keep=True)``) from made-up
    data, writing nothing: a process that is to draw many figures pays here what the first
    drawing of a layout costs (ticks, fonts, text layout), when it suits it (before it starts
    the processes that draw, which then inherit the drawn figures). Layouts already kept are
    skipped. What is drawn later does not depend on it (the figures are cleared)."""
    T = 200.0
    t = np.linspace(0.0, T, 4001)
    y = 10.0 * np.exp(-t / 20.0) * (1.0 + 0.5 * np.sin(t))
    tr = trace(t, y, 8, tail_length(t.size))
    zoom = Zoom(tr, tr, (90.0, 110.0), tr, tr, (0.0, 10.0))
    names = {n for _fn, needs in FIGURES.values() for n in needs} | {"psi_e"}
    tb = np.linspace(0.0, T, figdata.BOUND_SAMPLES)
    v = RunView("warm-up", "ok", T, T, t.size, frozenset(names), dict.fromkeys(names, tr),
                dict.fromkeys(("x", "y", "x_d", "y_d"), y) | {"x_end": y[-1:], "y_end": y[-1:]},
                {"tau_u": zoom, "tau_r": zoom},
                bound=Trace(tb, 29.0 * np.exp(-0.05 * tb) + 1.0, tb.size))
    for layout, draw in _SPECS.values():
        if (layout([v]), _OPTIONS["scale"], _save_dpi()) in _KEPT:
            continue
        fig, axes = _canvas(_KEPT, layout([v]))
        draw(axes, [v])
        fig.canvas.draw()


def _plot_new(stem: str, results) -> Any:
    views = _views(results, [stem])
    layout, draw = _SPECS[stem]
    fig, axes = _new(layout(views))
    draw(axes, views)
    return fig


def plot_trajectory(results: Sequence[Result] | Result):
    """Figure 2: the vessel's path in the x–y plane with the virtual target's (or the
    reference's)."""
    return _plot_new("fig2_trajectory", results)


def plot_position_errors(results: Sequence[Result] | Result):
    """Figure 3: ``R_e`` against the prescribed bound ``±b1(t)`` (linear and log scale), and
    ``ψ_e`` where the controller records it."""
    return _plot_new("fig3_position_errors", results)


def plot_velocity_errors(results: Sequence[Result] | Result):
    """Figure 4: velocity tracking errors ``u_e`` and ``r_e``."""
    return _plot_new("fig4_velocity_errors", results)


def plot_estimates(results: Sequence[Result] | Result, which: str):
    """Figures 5–7: adaptive estimates ``λ̂`` (``which="lambda"``), ``D̂`` or ``β̂``."""
    stem = {"lambda": "fig5_lambda_hat", "D": "fig6_D_hat", "beta": "fig7_beta_hat"}[which]
    return _plot_new(stem, results)


def plot_forces(r: Result):
    """Figure 8: quantized and unquantized force and moment, with a zoom where steps show."""
    return _plot_new("fig8_forces", r)


#: file stem -> (figure function, the signals it needs); a figure whose signals a run does not
#: record (a controller without λ̂ has no Figure 5) is skipped, not faked
FIGURES = {stem: (fn, figdata.NEEDS[stem]) for stem, fn in (
    ("fig2_trajectory", plot_trajectory),
    ("fig3_position_errors", plot_position_errors),
    ("fig4_velocity_errors", plot_velocity_errors),
    ("fig5_lambda_hat", lambda r: plot_estimates(r, "lambda")),
    ("fig6_D_hat", lambda r: plot_estimates(r, "D")),
    ("fig7_beta_hat", lambda r: plot_estimates(r, "beta")),
    ("fig8_forces", plot_forces))}


def stems_for(results: Sequence[Result | RunView], overlay: bool = False) -> list[str]:
    """The figures (file stems) that every one of ``results`` has the signals for; with
    ``overlay`` those of an overlay of several runs (Figure 8 is per run)."""
    return [stem for stem, (_fn, needs) in FIGURES.items()
            if all(n in r for r in results for n in needs)
            and not (overlay and stem == "fig8_forces")]


def figures_for(results: Sequence[Result | RunView]) -> list[str]:
    """The figure files (``stem.ext``) that every one of ``results`` has the signals for."""
    return [f"{stem}.{ext()}" for stem in stems_for(results)]


def save_figures(result: Result, out: str | Path) -> list[Path]:
    """Write Figures 2–8 of one run into ``out`` (those its signals allow); returns the paths."""
    return save_views([view(result)], out, stems_for([result]))


def save_overview(results: Sequence[Result], out: str | Path, prefix: str = "") -> list[Path]:
    """Four-scenario overlays of Figures 2–7 (Figure 8 is per run)."""
    stems = stems_for(results, overlay=True)
    return save_views(_views(results, stems), out, stems, prefix)


# ----------------------------------------------------------------------------------------------
# studies (consume the cases table of a sweep store)
# ----------------------------------------------------------------------------------------------
#: colours of run statuses in study figures (ok first)
STATUS_COLORS = {"ok": "tab:blue", "pp_violated": "tab:orange", "saturated": "tab:brown",
                 "singular": "tab:purple",
                 "diverged": "tab:red", "error": "black"}


def _statuses(df) -> list[str]:
    seen = list(dict.fromkeys(df["status"]))
    return [s for s in STATUS_COLORS if s in seen] + [s for s in seen if s not in STATUS_COLORS]


def _axis_label(name: str, unit: str) -> str:
    return f"{name} [{unit}]" if unit else name


def plot_study_metric(df, metric: str, unit: str = "", bound: float | None = None):
    """Histogram and empirical CDF of one metric over a study's cases (finite values), stacked
    by status; ``bound`` draws a vertical line (R_n = 1)."""
    y_all = np.asarray(df[metric], dtype=float)
    fin = np.isfinite(y_all)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=_fs(9.0, 3.6))
    if fin.any():
        bins = np.histogram_bin_edges(y_all[fin], bins=min(60, max(10, int(np.sqrt(fin.sum())))))
        groups = [(s, y_all[fin & np.asarray(df["status"] == s)]) for s in _statuses(df)]
        groups = [(s, y) for s, y in groups if y.size]
        a1.hist([y for _, y in groups], bins=bins, stacked=True, alpha=0.85,
                color=[STATUS_COLORS.get(s, "0.5") for s, _ in groups],
                label=[f"{s} ({y.size})" for s, y in groups])
        a1.legend(loc="best", fontsize=7)
        ys = np.sort(y_all[fin])
        a2.plot(ys, np.arange(1, ys.size + 1) / ys.size, color="tab:blue")
    if bound is not None:
        for ax in (a1, a2):
            ax.axvline(bound, color="k", ls="--", lw=1.0)
    a1.set_xlabel(_axis_label(metric, unit))
    a1.set_ylabel("cases")
    a2.set_xlabel(_axis_label(metric, unit))
    a2.set_ylabel("fraction of cases <= x")
    a1.set_title(f"{metric}: {int(fin.sum())} of {len(df)} cases with a value", fontsize=10)
    a2.set_title(f"{metric}: empirical CDF", fontsize=10)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.15, top=0.9, wspace=0.28)
    return fig


def plot_study_scatter(df, metric: str, fields: Sequence[str], unit: str = "",
                       kinds: dict[str, str] | None = None, units: dict[str, str] | None = None,
                       bound: float | None = None):
    """``metric`` against each varied field, coloured by status. ``kinds[field]`` is
    ``"number"`` (default), ``"log"`` (a log axis) or ``"category"`` (strings, booleans: a box
    and a jittered strip per value)."""
    kinds, units = kinds or {}, units or {}
    n = max(1, len(fields))
    cols = min(3, n)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=_fs(4.2 * cols, 3.4 * rows), squeeze=False)
    y = np.asarray(df[metric], dtype=float)
    status = np.asarray(df["status"])
    rng = np.random.default_rng(0)
    for ax, f in zip(axes.ravel(), fields, strict=False):
        kind = kinds.get(f, "number")
        if kind == "category":
            cats = [str(c) for c in dict.fromkeys(df[f])]
            xs = np.array([cats.index(str(v)) for v in df[f]], dtype=float)
            data = [y[(xs == i) & np.isfinite(y)] for i in range(len(cats))]
            ax.boxplot([d if d.size else [np.nan] for d in data], positions=range(len(cats)),
                       widths=0.5, showfliers=False)
            xs = xs + rng.uniform(-0.15, 0.15, xs.size)
            ax.set_xticks(range(len(cats)), cats)
        else:
            xs = np.asarray(df[f], dtype=float)
            if kind == "log":
                ax.set_xscale("log")
        for s in _statuses(df):
            m = status == s
            ax.scatter(xs[m], y[m], s=6 if s == "ok" else 10, alpha=0.6 if s == "ok" else 0.85,
                       color=STATUS_COLORS.get(s, "0.5"), label=s)
        if bound is not None:
            ax.axhline(bound, color="k", ls="--", lw=1.0)
        ax.set_xlabel(_axis_label(f, units.get(f, "")))
        ax.set_ylabel(_axis_label(metric, unit))
        ax.set_title(f"{metric} against {f}", fontsize=9)
        ax.legend(loc="best", fontsize=7)
    for ax in axes.ravel()[len(fields):]:
        ax.set_visible(False)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.12, top=0.93, wspace=0.3, hspace=0.5)
    return fig


#: the quantity of each signal an overlay may show (its unit: the vessel model's), or its unit
_UNITS = {"R_e": "length", "u_e": "speed", "r_e": "rate", "Q_tau_u": "force",
          "Q_tau_r": "moment", "psi_e": "rad", "lambda1_hat": "-", "lambda2_hat": "-"}


def _unit(v: RunView, name: str) -> str:
    q = _UNITS.get(name, "-")
    return v.unit(q) if q in figdata.SI_UNITS else q


def plot_overlay(results: Sequence[Result], name: str):
    """One signal of several runs on one axis (labels: the runs' names)."""
    views = _views(results, (), signals=(name,))
    fig, axes = _new(_OVERLAY)
    ax = axes[0]
    for i, v in enumerate(views):
        st = _style(i)
        _plot(ax, v.traces[name], label=v.label, **st)
        _mark_end(ax, v, st["color"])
    if name == "R_e" and views:
        bound = views[0].bound  # over the longest horizon of the views
        ax.plot(bound.t, bound.y, color="k", ls="--", lw=1.2, label="b1(t)", zorder=20)
        ax.set_yscale("log")
    else:
        _robust_ylim(ax, [v.traces[name] for v in views])
    ax.set_xlabel("t [s]")
    ax.set_ylabel(f"{name} [{_unit(views[0], name) if views else '-'}]")
    ax.legend(loc="best", fontsize=8)
    return fig


def save_comparison(results: Sequence[Result], out: str | Path,
                    quantities: Sequence[str]) -> list[Path]:
    """Overlay figures ``compare_<signal>.<ext>`` of the named signals of several runs."""
    out = Path(out)
    paths = []
    for q in quantities:
        fig = plot_overlay(results, q)
        fig.savefig(out / f"compare_{q}.{ext()}")
        plt.close(fig)
        paths.append(out / f"compare_{q}.{ext()}")
    return paths
