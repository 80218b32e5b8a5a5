"""Figures a reviewer would send back, mended (issue "a newcomer's first hour", item 5): each
test checks the property that was wrong. R_e is a distance under one upper bound curve;
overlaid runs differ in colour and line style and are drawn widest first, so coinciding curves
stay visible; axes carry the vessel model's units (and "non-dim." for the paper's forces); the
animation's command bars are scaled to the limits or a trailing window, not the whole run's
maximum; ``usvtrack plot`` redraws a saved run without simulating."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import usvtrack
from usvtrack.outputs import plots
from usvtrack.outputs.animate import BAR_WINDOW, bar_scales


def _short(name: str, T: float = 5.0) -> usvtrack.Scenario:
    return usvtrack.load_config(name).set("simulation.T", T)


@pytest.fixture(scope="module")
def paper_runs():
    return [usvtrack.simulate(usvtrack.paper_scenario(sc).set("simulation.T", 5.0))
            for sc in ("I", "II", "III")]


def _run_lines(ax):
    return [ln for ln in ax.get_lines() if not ln.get_label().startswith(("b1", "_"))]


def test_the_position_error_is_drawn_under_one_upper_bound(paper_runs):
    fig = plots.plot_position_errors(paper_runs)
    ax = fig.axes[0]
    bounds = [ln for ln in ax.get_lines() if ln.get_label().startswith("b1")]
    assert len(bounds) == 1 and np.all(bounds[0].get_ydata() > 0)
    assert not any("±" in ln.get_label() for ln in ax.get_lines())
    assert ax.get_ylim()[0] == 0.0
    for ln in _run_lines(ax):
        assert np.all(np.asarray(ln.get_ydata()) >= 0)
    plots.plt.close(fig)


def test_overlaid_runs_are_distinguishable_and_drawn_widest_first(paper_runs):
    fig = plots.plot_position_errors(paper_runs)
    lines = _run_lines(fig.axes[0])
    assert len(lines) == 3
    assert len({ln.get_color() for ln in lines}) == 3
    assert len({ln.get_linestyle() for ln in lines}) == 3
    widths = [ln.get_linewidth() for ln in lines]
    assert widths == sorted(widths, reverse=True) and widths[0] > widths[-1]
    orders = [ln.get_zorder() for ln in lines]
    assert orders == sorted(orders)  # later (narrower) curves on top
    plots.plt.close(fig)


def test_forces_carry_the_vessels_units():
    cs2 = usvtrack.simulate(_short("cs2-circle"))
    fig = plots.plot_forces(cs2)
    labels = [ax.get_ylabel() for ax in fig.axes if ax.get_ylabel()]
    assert "tau_u [N]" in labels and "tau_r [N m]" in labels
    assert fig.axes[0].get_xlabel() in ("", "t [s]")
    plots.plt.close(fig)
    paper = usvtrack.simulate(usvtrack.paper_scenario("I").set("simulation.T", 5.0))
    fig = plots.plot_forces(paper)
    labels = [ax.get_ylabel() for ax in fig.axes if ax.get_ylabel()]
    assert "tau_u [non-dim.]" in labels and "tau_r [non-dim.]" in labels
    plots.plt.close(fig)
    fig = plots.plot_trajectory(cs2)
    assert fig.axes[0].get_xlabel() == "x [m]"
    plots.plt.close(fig)


def test_command_limits_are_the_actuators_or_the_thrusters():
    otter = usvtrack.load_config("otter-waypoints-gauss-markov")
    u, r = otter.command_limits()
    assert u == pytest.approx(239.364, abs=1e-3) and r == pytest.approx(73.624, abs=1e-3)
    u, r = usvtrack.load_config("cs2-circle").command_limits()  # docs/models.md's figures
    assert u == pytest.approx(7.95, abs=0.005) and r == pytest.approx(0.743, abs=0.0005)
    paper = usvtrack.paper_scenario("I")
    assert paper.command_limits() == (None, None)
    limited = paper.set_all([("actuator.tau_u_max", 0.3), ("actuator.tau_r_max", 0.1)])
    assert limited.command_limits() == (0.3, 0.1)


def test_animation_bars_use_the_limits_or_a_trailing_window():
    s = usvtrack.paper_scenario("I").set("simulation.T", 40.0)
    r = usvtrack.simulate(s)
    t, q_u, q_r = r.t, r["Q_tau_u"], r["Q_tau_r"]
    idx = np.linspace(0, t.size - 1, 50).round().astype(int)
    (su, sr), what = bar_scales(s, t, q_u, q_r, idx)
    assert "last 10 s" in what
    late = idx[-1]
    window = (t >= t[late] - BAR_WINDOW) & (t <= t[late])
    assert su[-1] == np.abs(q_u[window]).max() and sr[-1] == np.abs(q_r[window]).max()
    # the whole run's maximum (the first transient) would leave the late bars nearly empty;
    # against the trailing window the late command fills its bar
    assert abs(q_u[late]) / np.abs(q_u).max() < 0.05 < abs(q_u[late]) / su[-1]
    cs2 = _short("cs2-circle", 2.0)
    rc = usvtrack.simulate(cs2)
    (su, sr), what = bar_scales(cs2, rc.t, rc["Q_tau_u"], rc["Q_tau_r"], idx[:3])
    assert what == "limit" and su[0] == cs2.command_limits()[0]


def test_plot_redraws_a_saved_run_in_another_format(tmp_path):
    run = tmp_path / "run"
    f = tmp_path / "s.toml"
    f.write_text("[simulation]\nT = 3.0\n")
    cli = [sys.executable, "-m", "usvtrack"]
    assert subprocess.run([*cli, "run", str(f), "--out", str(run)],
                          capture_output=True).returncode == 0
    pngs = sorted(p.stem for p in run.glob("*.png"))
    p = subprocess.run([*cli, "plot", str(run), "--out", str(tmp_path / "svg"), "--format",
                        "svg", "--style", "paper"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert sorted(x.stem for x in (tmp_path / "svg").glob("*.svg")) == pngs and pngs
    bad = subprocess.run([*cli, "plot", str(tmp_path / "nope"), "--out", str(tmp_path / "o")],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "RUN_DIR" in bad.stderr
    assert not (tmp_path / "o").exists()
    again = subprocess.run([*cli, "plot", str(run), "--out", str(tmp_path / "svg")],
                           capture_output=True, text=True)
    assert again.returncode == 2 and "--overwrite" in again.stderr


def test_a_run_that_ended_ok_outside_the_bound_says_so_in_the_legend():
    s = usvtrack.paper_scenario("I").set_all([
        ("controller.name", "open-loop"), ("controller.tau_u", 0.0), ("controller.tau_r", 0.0),
        ("simulation.T", 20.0)])
    r = usvtrack.simulate(s)
    assert r.status == "ok" and not r.summary["bound_kept"]
    fig = plots.plot_position_errors([r])
    assert [ln.get_label() for ln in _run_lines(fig.axes[0])] == [
        f"{s.name} (ok, bound not kept)"]
    plots.plt.close(fig)


def test_a_turning_circle_marks_its_numbers_and_shows_the_settling():
    from usvtrack.studies.manoeuvre import manoeuvre_figure, scenario, turning_numbers

    res = usvtrack.simulate(scenario("otter", "turning-circle"))
    nums = turning_numbers(res)
    fig = manoeuvre_figure(res, "turning-circle")
    track, rates = fig.axes[0], fig.axes[1]
    marks = [ln for ln in track.get_lines() if ln.get_marker() == "o"]
    # the 180° mark sits at the tactical diameter's transfer
    assert len(marks) == 2 and marks[1].get_xdata()[0] == pytest.approx(
        nums["tactical_diameter"], rel=1e-9)
    assert track.get_xlabel() == "y (transfer) [m]"
    psi = res["psi"] - res["psi"][0]
    t_turn = res.t[np.flatnonzero(np.abs(psi) >= 2 * np.pi)[0]]
    assert rates.get_xlim() == pytest.approx((0.0, t_turn)) and t_turn < res.t[-1] / 10
    plots.plt.close(fig)
