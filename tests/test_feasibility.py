"""The feasibility oracle (docs/feasibility.md): a witness only with a replay that keeps the
bound, a proof only with a certificate whose numbers hold, undecided otherwise; the replay
controller; bad input refused before anything is created."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("casadi")

import usvtrack  # noqa: E402
from usvtrack.cli import main  # noqa: E402
from usvtrack.config import load_config, preset  # noqa: E402
from usvtrack.core.params import ConfigError  # noqa: E402
from usvtrack.studies.feasibility import (  # noqa: E402
    check_options,
    feasibility,
    impulse_envelope,
    reach,
    replay_scenario,
    speed_envelope,
    verdict_key,
)


def _short(s, T):
    return s.replace(simulation=s.simulation.replace(T=T))


def test_the_replay_controller_sends_each_entry_on_its_interval_and_holds_the_last():
    s = preset("cs2-circle").set_all([
        ("controller.name", "replay"), ("controller.dt", 0.5),
        ("controller.tau_u", [1.0, 2.0, 3.0]), ("controller.tau_r", [0.0, 0.1, 0.2]),
        ("simulation.T", 2.0)])
    r = usvtrack.simulate(s)
    k = np.arange(len(r))  # sample k lies in [j dt, (j+1) dt) with j = k // 500 (Ts = 1 ms)
    j = np.minimum(k // 500, 2)
    np.testing.assert_array_equal(r["tau_u"], np.array([1.0, 2.0, 3.0])[j])
    np.testing.assert_array_equal(r["tau_r"], np.array([0.0, 0.1, 0.2])[j])
    assert r.status == "ok"


def test_a_replay_table_must_be_whole():
    s = preset("cs2-circle")
    with pytest.raises(ConfigError, match=r"controller.tau_r = '2 entries': must have as many "
                       r"entries as controller.tau_u \(3\)"):
        s.set_all([("controller.name", "replay"), ("controller.tau_u", [1.0, 2.0, 3.0]),
                   ("controller.tau_r", [0.0, 0.1])])
    with pytest.raises(ConfigError, match=r"controller.tau_u\[1\]"):
        s.set_all([("controller.name", "replay"), ("controller.tau_u", [1.0, math.nan]),
                   ("controller.tau_r", [0.0, 0.1])])


def test_the_speed_envelope_bounds_the_top_speed_and_every_run():
    s = preset("cs2-circle")
    env = speed_envelope(s, np.zeros(3), np.zeros((1, 2)))
    # the steady top speed: X_u u + X_uu u^2 + X_uuu u^3 = the full surge force (closed form)
    v = s.vessel
    X_max = s.command_limits()[0]
    roots = np.roots([v.X_uuu, v.X_uu, v.X_u, -X_max])
    top = max(r.real for r in roots if abs(r.imag) < 1e-12)
    assert top <= env["V_max"] <= 1.5 * top
    for tau_r in (0.0, 0.7, -0.7):  # full ahead, straight and turning hard both ways
        r = usvtrack.simulate(_short(s.set_all([
            ("controller.name", "open-loop"), ("controller.tau_u", X_max),
            ("controller.tau_r", tau_r), ("quantizer.u.kind", "none"),
            ("quantizer.r.kind", "none")]), 60.0), log_every=100)
        c, sn = np.cos(r["psi"]), np.sin(r["psi"])
        speed = np.hypot(r["u"] * c - r["v"] * sn, r["u"] * sn + r["v"] * c)
        assert speed.max() < env["V_max"]
        if tau_r == 0.0:  # straight ahead, it settles at the closed-form top speed
            assert speed[-1] == pytest.approx(top, rel=1e-3)


def _limited(tau_u_max, tau_r_max, T):
    """paper-I with force limits and without the disturbance (its vessel has Kirchhoff's
    form: the impulse envelope applies)."""
    return _short(preset("paper-I").set_all([
        ("actuator.kind", "saturation"), ("actuator.tau_u_max", tau_u_max),
        ("actuator.tau_r_max", tau_r_max), ("disturbance.kind", "none"),
        ("quantizer.u.kind", "none"), ("quantizer.r.kind", "none")]), T)


def test_the_impulse_envelope_holds_on_random_admissible_runs_and_ignores_the_yaw_moment():
    s = _limited(0.3, 0.5, 60.0)
    v = s.vessel
    imp = impulse_envelope(s, np.zeros(3), np.zeros((1, 2)))
    assert imp["applies"] and imp["F_t"] == pytest.approx(0.3)
    # straight ahead at full force the hull settles where d_u u + d_u2 u^2 + d_u3 u^3 = 0.3
    top = max(r.real for r in np.roots([v.d_u3, v.d_u2, v.d_u, -0.3]) if abs(r.imag) < 1e-12)
    assert top <= imp["V_max"] <= 1.05 * top  # no sway force: the bound is the surge's own
    env = speed_envelope(s, np.zeros(3), np.zeros((1, 2)))
    assert imp["V_max"] < env["V_max"]  # the energy bound lets yaw power in
    # the same impulse bound whatever the yaw moment may be
    assert impulse_envelope(_limited(0.3, 50.0, 60.0), np.zeros(3), np.zeros((1, 2)))[
        "V_max"] == pytest.approx(imp["V_max"], rel=1e-12)
    rng = np.random.default_rng(7)
    m11, m22 = v.m11, v.m22
    for _ in range(4):  # random commands inside the limits, held 1 s each
        U = rng.uniform(-1.0, 1.0, (2, 60)) * np.array([[0.3], [0.5]])
        r = usvtrack.simulate(replay_scenario(s, U, 1.0, 60.0), log_every=10)
        p = np.hypot(m11 * r["u"], m22 * r["v"])  # |p|, p = (m11 u, m22 v)
        assert np.all(p <= imp["p0"] + imp["F_t"] * r.t + 1e-12)
        assert np.all(0.5 * p * p <= imp["W0"] + imp["Q_max"] * r.t + 1e-12)
        assert np.all(0.5 * p * p <= imp["W_max"])
        # and the distance covered never exceeds the reach of both bounds
        d = np.hypot(r["x"] - r["x"][0], r["y"] - r["y"][0])
        assert np.all(d <= reach(env, r.t, imp) + 1e-12)


def test_the_impulse_bound_proves_what_the_energy_bound_cannot():
    # the paper's vessel at 0.3 of surge force (straight-line top speed 2.45) with a large yaw
    # moment; a line at 2.6: the energy bound lets the yaw power in and proves nothing, the
    # impulse bound does
    s = _limited(0.3, 2.0, 60.0).set_all([
        ("reference.kind", "line"), ("reference.U", 2.6), ("reference.x0", 1.0),
        ("initial.x", 0.0), ("initial.y", 0.0), ("initial.psi", 0.0), ("initial.u", 0.0),
        ("initial.v", 0.0), ("initial.r", 0.0), ("performance.b0", 5.0),
        ("performance.b_inf", 0.5)])
    env = speed_envelope(s, np.zeros(3), np.zeros((1, 2)))
    imp = impulse_envelope(s, np.zeros(3), np.zeros((1, 2)))
    assert imp["V_max"] < 2.6 < env["V_max"]
    from usvtrack.studies.feasibility import certificate, check_options, world

    _, grid, N = check_options(s, None, None)
    w = world(s, grid, N)
    assert certificate(s, w, env) is None
    cert = certificate(s, w, env, imp)
    assert cert is not None and cert["bounds"] == ["energy", "impulse"]
    assert cert["distance"] - cert["reach"] > cert["b1"]


def test_the_impulse_envelope_says_where_it_does_not_apply():
    imp = impulse_envelope(preset("cs2-circle"), np.zeros(3), np.zeros((1, 2)))
    assert not imp["applies"] and "m23" in imp["why"]


def test_a_verdict_is_keyed_by_its_question_and_the_loops_it_runs_not_by_the_law(monkeypatch):
    s = preset("paper-I")
    key = verdict_key(s)
    assert verdict_key(s.set("controller.name", "robust")) == key
    assert verdict_key(s.set("controller.name", "open-loop")) == key
    # a law loaded from a path: its source is in neither loop the oracle runs
    monkeypatch.syspath_prepend(str(Path(__file__).parent.parent / "examples" / "plugins"))
    assert verdict_key(s.set("controller.name", "pd_heading:PDHeading")) == key
    assert verdict_key(s.set("disturbance.k_d", 0.02)) != key
    assert verdict_key(s, horizon=20.0) != key
    import usvtrack.sim.compose as compose

    real = compose.loop_module

    class Renamed:
        __name__ = "another_loop"

    monkeypatch.setattr(compose, "loop_module", lambda sc: Renamed)
    assert verdict_key(s) != key  # a loop with other sources: another key
    monkeypatch.setattr(compose, "loop_module", real)


def test_an_open_loop_scenario_has_a_replay_and_a_verdict_key():
    # (it was refused: open-loop's scalar tau_u went into replay's list field)
    s = _short(preset("paper-I").set_all([("controller.name", "open-loop"),
                                          ("controller.tau_u", 0.2)]), 2.0)
    w = replay_scenario(s, np.full((2, 4), 0.1), 0.5, 2.0)
    assert w.controller_name == "replay" and w.controller.tau_u == (0.1,) * 4
    assert w.controller.dt == 0.5 and w.simulation.T == 2.0
    assert verdict_key(s) == verdict_key(s.set("controller.name", "paper"))


def _line(speed):
    return preset("cs2-circle").set_all([
        ("reference.kind", "line"), ("reference.U", speed), ("reference.x0", 1.0),
        ("initial.x", 0.0), ("initial.y", 0.0), ("performance.b0", 2.0),
        ("performance.b_inf", 0.1)])


def test_a_reference_faster_than_the_vessel_is_proven_infeasible(tmp_path):
    s = _short(_line(3.0), 30.0)
    doc = feasibility(s, tmp_path)
    assert doc["verdict"] == "infeasible"
    cert = doc["certificate"]
    assert cert["kind"] == "speed-envelope"
    # the certificate's own inequality, and the line's closed form |p_d(t) − p(0)| = x_d(0) + U t
    assert cert["distance"] - cert["reach"] > cert["b1"]
    x_d0 = s.eta_d0[0]
    assert cert["distance"] == pytest.approx(abs(x_d0 + 3.0 * cert["t"]), rel=1e-9)
    assert cert["reach"] <= doc["speed_envelope"]["V_max"] * cert["t"]
    b1 = (s.performance.b0 - s.performance.b_inf) * math.exp(-s.performance.l * cert["t"]) \
        + s.performance.b_inf
    assert cert["b1"] == pytest.approx(b1, rel=1e-12)
    assert doc["witness"] is None and not (tmp_path / "witness.toml").exists()
    assert json.loads((tmp_path / "feasibility.json").read_text())["verdict"] == "infeasible"


def test_the_time_to_gather_speed_proves_what_top_speed_alone_does_not(tmp_path):
    # 1.1 m/s: above CyberShip II's steady top speed (1.0 m/s), below its envelope V_max
    # (1.14): V_max t never falls behind the reference, but from rest the vessel gains energy
    # at most at P_max, and the distance it loses while it gathers speed is not made up
    s = _short(_line(1.1), 40.0)
    doc = feasibility(s, tmp_path)
    env, cert = doc["speed_envelope"], doc["certificate"]
    assert 1.0 < 1.1 < env["V_max"]
    assert doc["verdict"] == "infeasible"
    assert cert["distance"] - cert["reach"] > cert["b1"]
    assert cert["distance"] - env["V_max"] * cert["t"] < cert["b1"]  # top speed alone: no proof
    # the reach is the integral of the speed bound sqrt(2 min(E_max, P_max t)/lambda) from rest
    t = cert["t"]
    t_sat = env["E_max"] / env["P_max"]
    V = math.sqrt(2.0 * env["E_max"] / env["lambda_uv"])
    exact = V * (2.0 / 3.0 * t_sat + (t - t_sat)) if t > t_sat else V * 2 / 3 * t**1.5 / t_sat**0.5
    # the right Riemann sum of a rising speed bounds its integral from above, by at most one
    # step of the largest speed (the world's step: half a substep, grid / 8)
    assert exact <= cert["reach"] <= exact + V * doc["grid_s"] / 8


def test_a_turn_the_vessel_cannot_make_but_no_proof_covers_is_undecided(tmp_path):
    # a 0.5 m circle at 0.6 m/s (1.2 rad/s) to 5 cm: slower than the vessel can go, tighter
    # than it can turn; the speed envelope says nothing about turning
    s = _short(preset("cs2-circle").set_all([
        ("reference.R", 0.5), ("reference.U", 0.6), ("reference.yc", 0.5),
        ("initial.x", 0.0), ("initial.y", 0.0), ("performance.b0", 0.5),
        ("performance.b_inf", 0.05), ("performance.l", 1.0)]), 12.0)
    doc = feasibility(s, tmp_path, rounds=1, grid=0.4)
    assert doc["certificate"] is None
    assert doc["verdict"] == "undecided"
    assert doc["witness"]["max_R_n"] >= 1.0
    assert not (tmp_path / "witness.toml").exists()


def test_a_feasible_scenario_has_a_witness_that_runs_alone(tmp_path, capsys):
    out = tmp_path / "feas"
    assert main(["feasibility", "cs2-circle", "--horizon", "20", "--out", str(out),
                 "--no-progress"]) == 0
    line = capsys.readouterr().out.strip()
    assert line.startswith("cs2-circle: feasible over 20 s — the witness keeps max R_n = ")
    assert "\n" not in line
    doc = json.loads((out / "feasibility.json").read_text())
    assert doc["verdict"] == "feasible"
    assert {"verdict", "certificate", "witness", "solver", "grid_s", "horizon_s", "wall_s",
            "approximations"} <= set(doc)
    assert any("quantizer.u = 'hlq'" in a for a in doc["approximations"])
    # the witness on its own: a scenario file any user can run, the same run to the bit
    ws = load_config(out / "witness.toml")
    assert ws.controller_name == "replay"
    assert ws.simulation.T == 20.0
    r = usvtrack.simulate(ws)
    assert r.status == "ok"
    assert r.summary["max_R_n"] == doc["witness"]["max_R_n"] < 1.0
    # the same chain as the scenario: only the controller and the horizon differ
    base = preset("cs2-circle")
    for slot in ("vessel", "reference", "quantizer_u", "quantizer_r", "thruster", "actuator",
                 "disturbance", "initial", "performance"):
        assert getattr(ws, slot) == getattr(base, slot), slot


@pytest.mark.parametrize(("args", "field"), [
    (["--grid", "0.003"], "--grid = 0.003: must be a multiple of 8 Ts"),
    (["--grid", "0.0035"], "--grid = 0.0035: must be a positive multiple of simulation.Ts"),
    (["--horizon", "0.0005"], "--horizon = 0.0005: must be a positive multiple"),
    (["--margin", "1.5"], "argument --margin: must be a number >= 0 and < 1"),
    (["--horizon", "-3"], "argument --horizon: must be a number > 0"),
])
def test_bad_input_is_one_line_and_creates_nothing(tmp_path, capsys, args, field):
    out = tmp_path / "never"
    try:
        code = main(["feasibility", "cs2-circle", "--out", str(out), *args])
    except SystemExit as exc:  # argparse's own checks
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err
    assert field in err
    assert len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_the_default_grid_has_at_most_300_intervals_on_whole_substeps():
    s = preset("cs2-circle")
    horizon, grid, N = check_options(s, None, None)
    assert horizon == 300.0 and N <= 300
    assert round(grid / 0.008) * 0.008 == pytest.approx(grid)
    assert N * grid >= horizon


def test_the_benchmark_shows_each_scenarios_verdict_and_whose_failure_a_loss_is(tmp_path):
    from usvtrack.studies.benchmark import run_benchmark

    suite = tmp_path / "tiny.toml"
    suite.write_text('''[suite]
name = "tiny"
description = "The paper's law on CyberShip II's circle, 40 s, unquantized."
horizon = 40.0

[controllers.paper]
"controller.name" = "paper"

[quantizers.none]
"quantizer.u.kind" = "none"
"quantizer.r.kind" = "none"

[[scenarios]]
name = "cs2-circle"
base = "cs2-circle"
''')
    rows = run_benchmark(suite, tmp_path / "out", workers=1, figures=False, feasibility=True)
    (row,) = rows
    doc = json.loads((tmp_path / "out" / "feasibility.json").read_text())
    assert doc["cs2-circle"]["verdict"] == row["verdict"] == "feasible"
    assert doc["cs2-circle"]["witness_max_R_n"] < 1.0
    md = (tmp_path / "out" / "leaderboard.md").read_text()
    assert "## Feasibility" in md and "| cs2-circle | feasible |" in md
    # the paper's law with its published gains saturates CyberShip II's propellers
    assert row["status"] == "saturated"
    assert "✗ saturated†" in md
    assert "| paper | 0 (0 %) | 0 (0 %) | 1 | 1 |" in md


def test_a_plan_keeps_its_headroom_on_each_side_of_the_point_nearest_zero():
    from usvtrack.studies.feasibility import _kept

    lo, hi = _kept(np.array([-2.0, 0.0, 0.5, -3.0]), np.array([2.0, 4.0, 2.5, -1.0]), 0.3)
    # ±L -> ±0.7 L; [0, h] -> [0, 0.7 h]; a range off zero keeps its end nearest zero
    np.testing.assert_allclose(lo, [-1.4, 0.0, 0.5, -2.4])
    np.testing.assert_allclose(hi, [1.4, 2.8, 0.5 + 0.7 * 2.0, -1.0])
    np.testing.assert_allclose(_kept(-1.0, 1.0, 0.0), (-1.0, 1.0))


def test_where_no_nominal_plan_survives_the_quantizer_a_robust_plan_is_the_witness(tmp_path):
    # the stress study's `actuator` family, case 170 (tau_r_max = 0.165 N m behind the HLQ,
    # whose highest level reachable under it is 0.146): the nominal plans use the whole yaw
    # moment and race to 5 m/s, and their replays leave the funnel within seconds; the robust
    # plan (30 % headroom, the reference's speed, a tighter LQR) is kept by its replay
    from usvtrack.studies.montecarlo import stress_text
    from usvtrack.studies.study import loads_study

    s = loads_study(stress_text("actuator", base="robust-I")).case(170)[0]
    assert s.actuator.tau_r_max == pytest.approx(0.1653, abs=1e-4)
    doc = feasibility(s, tmp_path, horizon=20.0, grid=0.672)
    nominal = [r for r in doc["rounds"] if r["plan"] == "nominal"]
    assert len(nominal) == 3 and all(r["replay_max_R_n"] > 1.0 for r in nominal)
    assert doc["verdict"] == "feasible" and doc["solver"]["plan"] == "robust"
    r = usvtrack.simulate(load_config(tmp_path / "witness.toml"))
    assert r.status == "ok" and r.summary["max_R_n"] == doc["witness"]["max_R_n"] < 1.0
    # the plans themselves: the nominal one rides the yaw limit, the robust one keeps 30 % off
    from usvtrack.studies.feasibility import NOMINAL, ROBUST, solve, world

    horizon, grid, N = check_options(s, 20.0, 0.672)
    w = world(s, grid, N)
    lim = np.array([s.actuator.tau_u_max, s.actuator.tau_r_max])
    peak = {k.name: np.max(np.abs(solve(s, w, grid, N, kind=k).U), axis=1) / lim
            for k in (NOMINAL, ROBUST)}
    assert peak["nominal"][1] > 0.99
    assert np.all(peak["robust"] <= 0.7 + 1e-6)
