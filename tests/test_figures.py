"""Figures: min/max decimation to the pixel columns of the axes, exact robust y-ranges from the
tails of the signals, reused figures that give the same files as new ones whatever was drawn
before, PNG files with the pixels of ``savefig``; and ``usvtrack paper`` ended by a signal or a
failing worker in one line, leaving nothing behind."""

from __future__ import annotations

import hashlib
import signal
import subprocess
import sys
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest
from PIL import Image

import usvtrack
from usvtrack.outputs import plots
from usvtrack.outputs.figdata import envelope, percentiles, tail_length, trace


# ---------------------------------------------------------------- decimation, y-ranges
def test_envelope_keeps_every_extreme_of_every_bucket_in_time_order():
    rng = np.random.default_rng(1)
    n, buckets = 200_001, 805
    t = np.arange(n) * 1e-3
    y = np.cumsum(rng.normal(size=n))
    y[123_457] += 1e3  # a one-sample spike
    te, ye = envelope(t, y, buckets)
    assert te.size <= 2 * buckets + 2 and np.all(np.diff(te) >= 0)
    assert te[0] == t[0] and te[-1] == t[-1]
    assert ye.max() == y.max() and ye.min() == y.min()
    m = -(-n // buckets)
    for b in range(0, n // m, 97):  # each bucket's extremes are among the points kept
        seg = y[b * m:(b + 1) * m]
        kept = ye[(te >= t[b * m]) & (te <= t[min(n, (b + 1) * m) - 1])]
        assert seg.max() in kept and seg.min() in kept
    short = np.arange(1000.0)
    assert envelope(short, short, buckets)[0] is short  # fewer samples than columns: all


@pytest.mark.parametrize("sizes", [(200_001,), (200_001, 37_655, 200_001, 46_979), (150,),
                                   (3, 7, 250)])
def test_percentiles_from_tails_equal_numpy_on_all_samples(sizes):
    rng = np.random.default_rng(len(sizes))
    ys = [rng.standard_t(2, size=n) for n in sizes]
    tail = tail_length(sum(sizes))
    traces = [trace(np.arange(y.size, dtype=float), y, 800, tail) for y in ys]
    ps = (0.05, 0.2, 99.8, 99.95)  # within the tails kept for 0.2-99.8 %
    assert percentiles(traces, ps) == list(np.percentile(np.concatenate(ys), ps))


def test_layout_columns_are_the_pixel_width_of_the_axes():
    dpi = plots._save_dpi()
    for layout in (plots._TRAJECTORY, plots._ERRORS3, plots._TWO_PANEL, plots._FORCES,
                   plots._OVERLAY):
        fig, axes = plots._new(layout, dpi=dpi)
        fig.canvas.draw()
        for col in range(layout.cols):
            width = axes[col].get_window_extent().width
            assert layout.columns(col, dpi=dpi) == pytest.approx(width, abs=1.0)
        plt.close(fig)


# ---------------------------------------------------------------- reused figures, files
def _short(which: str, quantizer: str = "hlq", T: float = 40.0):
    s = usvtrack.paper_scenario(which, quantizer=quantizer)
    return usvtrack.simulate(s.replace(simulation=s.simulation.replace(T=T)))


@pytest.fixture(scope="module")
def views():
    """Views of short runs: two that keep the bound and one that diverges (paper-II, 37.7 s)."""
    runs = [_short("I"), _short("II"), _short("III", "none", 20.0)]
    rows = sum(len(r) for r in runs)
    return [plots.view(r, overlay_rows=rows) for r in runs]


def _digests(paths) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in paths}


def _draw_all(views, out: Path, keep: bool, order=None) -> dict[str, str]:
    got = {}
    for i in order or range(len(views)):
        paths = plots.save_views([views[i]], out / str(i), plots.stems_for([views[i]]), keep=keep)
        got |= {f"{i}/{k}": d for k, d in _digests(paths).items()}
    ov = plots.stems_for(views, overlay=True)
    return got | _digests(plots.save_views(views, out / "ov", ov, prefix="ov_", keep=keep))


def test_reused_figures_give_the_files_of_new_ones_in_any_order(views, tmp_path):
    fresh = _draw_all(views, tmp_path / "fresh", keep=False)
    plots.warm_up()
    assert _draw_all(views, tmp_path / "kept", keep=True) == fresh
    assert _draw_all(views, tmp_path / "again", keep=True, order=(2, 0, 1)) == fresh


def test_tick_labels_measured_once_give_the_files_of_matplotlibs_own_measure(views, tmp_path,
                                                                            monkeypatch):
    once = _draw_all(views, tmp_path / "once", keep=False)
    monkeypatch.setattr(plots, "_measure_tick_labels_once", lambda axis: None)
    assert _draw_all(views, tmp_path / "twice", keep=False) == once


def _aligned_pixels() -> np.ndarray:
    fig, axes = plots._new(plots._ERRORS2)
    axes[0].plot([0, 1], [0, 123456.0])  # wide tick labels on the upper axes only
    axes[1].plot([0, 1], [0, 1])
    axes[0].set_ylabel("upper")
    axes[1].set_ylabel("lower")
    fig.align_ylabels(axes)
    fig.canvas.draw()
    lower = axes[1].yaxis.label.get_window_extent().x0
    pixels = np.asarray(fig.canvas.buffer_rgba()).copy()
    plt.close(fig)
    return lower, pixels


def test_aligned_labels_are_still_measured_over_their_siblings(monkeypatch):
    lower, once = _aligned_pixels()
    monkeypatch.setattr(plots, "_measure_tick_labels_once", lambda axis: None)
    lower_twice, twice = _aligned_pixels()
    assert np.array_equal(once, twice)
    assert lower == lower_twice
    fig, axes = plots._new(plots._ERRORS2)  # not aligned: the lower label sits further right
    axes[1].plot([0, 1], [0, 1])
    axes[1].set_ylabel("lower")
    fig.canvas.draw()
    assert axes[1].yaxis.label.get_window_extent().x0 > lower + 5
    plt.close(fig)


def test_png_files_hold_the_pixels_savefig_writes(views, tmp_path):
    for stem in plots.stems_for(views[1:2]):
        path, = plots.save_views(views[1:2], tmp_path, [stem])
        fig, axes = plots._new(plots._SPECS[stem][0](views[1:2]))
        plots._SPECS[stem][1](axes, views[1:2])
        fig.savefig(tmp_path / "ref.png")
        plt.close(fig)
        ours, ref = Image.open(path), Image.open(tmp_path / "ref.png")
        assert ours.info["dpi"] == pytest.approx(ref.info["dpi"], abs=0.01)
        assert ours.info["Software"] == ref.info["Software"]
        assert np.array_equal(np.asarray(ours.convert("RGB")), np.asarray(ref.convert("RGB"))), \
            stem


def test_public_plot_functions_still_take_results():
    r = _short("II")
    for fig in (plots.plot_trajectory(r), plots.plot_position_errors([r, r]),
                plots.plot_velocity_errors(r), plots.plot_estimates(r, "D"),
                plots.plot_forces(r), plots.plot_overlay([r], "u_e")):
        assert fig.axes
        plt.close(fig)


# ---------------------------------------------------------------- usvtrack paper: failures
def _paper(tmp_path: Path, prelude: str = "", **kw) -> subprocess.Popen:
    code = (f"import signal\nsignal.signal(signal.SIGINT, signal.default_int_handler)\n"
            f"{prelude}\nimport sys\nfrom usvtrack.cli import entry\n"
            f"sys.argv = ['usvtrack', 'paper', '--out', {str(tmp_path / 'paper')!r}]\nentry()\n")
    return subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=tmp_path, **kw)


def _left(tmp_path: Path) -> list[str]:
    return sorted(p.name for p in tmp_path.iterdir())


@pytest.mark.parametrize("sig, code, word, delay", [
    (signal.SIGINT, 130, "interrupted", 1.5), (signal.SIGINT, 130, "interrupted", 3.0),
    (signal.SIGTERM, 143, "terminated", 2.5)])
def test_a_signal_ends_paper_in_one_line_with_nothing_written(tmp_path, sig, code, word, delay):
    proc = _paper(tmp_path)
    time.sleep(delay)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    if proc.returncode == 0:  # it finished first: then it is whole
        assert (tmp_path / "paper" / "report.md").exists()
        return
    assert proc.returncode == code, err
    assert err.strip().splitlines() == [f"usvtrack: {word} ({sig.name}); nothing was written"]
    assert _left(tmp_path) == []


_WHO_LOADS = (
    "import sys\nimport usvtrack.outputs.paper_runs as pr\nimport usvtrack.outputs.report as r\n"
    "sim, draw, render = pr._simulate, r._draw, r.render_report\n"
    "def simulate(*a):\n"
    "    out = sim(*a)\n"
    "    assert 'matplotlib' not in sys.modules, 'matplotlib in the simulation process'\n"
    "    return out\n"
    "def drawn(*a):\n"
    "    assert 'numba' not in sys.modules, 'numba in a drawing process'\n"
    "    return draw(*a)\n"
    "def rendered(*a):\n"
    "    print('numba here:', 'numba' in sys.modules, 'usvtrack.config' in sys.modules)\n"
    "    return render(*a)\n"
    "pr._simulate, r._draw, r.render_report = simulate, drawn, rendered\n")


def test_paper_loads_numba_and_matplotlib_each_in_one_process_only(tmp_path):
    """The simulation process imports no matplotlib; this process and the drawing processes
    no numba and no Scenario (what lets them start on both cores at once, docs/speed.md)."""
    proc = _paper(tmp_path, _WHO_LOADS)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    assert "numba here: False False" in out
    assert len(list((tmp_path / "paper").rglob("*.png"))) == 68


def test_figure_settings_known_without_matplotlib_are_those_plots_writes_with():
    code = ("import sys\nfrom usvtrack.outputs.report import _figure_settings as f\n"
            "known = [f(None), f('paper')]\nassert 'matplotlib' not in sys.modules\n"
            "from usvtrack.outputs import plots\n"
            "used = [(plots._save_dpi(), plots._OPTIONS['scale'])]\n"
            "plots.figure_options('svg', 'paper')\n"
            "used.append((plots._save_dpi(), plots._OPTIONS['scale']))\n"
            "print(known == used, known)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.startswith("True [(130.0, 1.0), (130.0, 0.5)]"), out


_FAIL_FIG8 = ("import os\nimport usvtrack.outputs.plots as p\n"
              "layout, draw = p._SPECS['fig8_forces']\n"
              "def failing(axes, views):\n"
              "    if views[0].name == 'paper-II':  # not the warm-up\n"
              "        {}\n"
              "    draw(axes, views)\n"
              "p._SPECS['fig8_forces'] = (layout, failing)\n")


@pytest.mark.parametrize("prelude, words", [
    (_FAIL_FIG8.format("raise OSError(28, 'No space left on device')"),
     ("paper-II/fig8_forces", "OSError", "No space left")),
    (_FAIL_FIG8.format("os._exit(3)"), ("figures", "drawing process died")),
    ("import usvtrack.outputs.paper_runs as r\n"
     "def failing(cfg, res): raise MemoryError('record')\nr._record = failing",
     ("simulation process failed", "MemoryError")),
])
def test_a_failing_worker_is_one_line_and_nothing_is_left(tmp_path, prelude, words):
    proc = _paper(tmp_path, prelude)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert all(w in lines[0] for w in words), lines[0]
    assert _left(tmp_path) == []
