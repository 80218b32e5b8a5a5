"""Components of the world beyond the paper: the uniform quantizer, rate-limited actuators and
Gauss-Markov disturbance forces (each also goes through the contract tests by being
registered)."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import usvtrack
from usvtrack.control.openloop import OpenLoopParams
from usvtrack.control.uniform import UniformParams, UniformQuantizer
from usvtrack.models.gauss_markov import GaussMarkovParams
from usvtrack.models.rate_limit import RateLimitParams


@settings(max_examples=300, deadline=None)
@given(st.floats(-100, 100), st.floats(1e-4, 10))
def test_uniform_quantizer_error_is_at_most_half_a_step(tau, step):
    p = UniformQuantizer.kernel_params(UniformParams(step=step), None)
    q, _ = UniformQuantizer.kernels["step"](tau, (0.0,), p)
    k = q / step
    assert abs(q - tau) <= 0.5 * step * (1 + 1e-12) and abs(k - round(k)) < 1e-9


def _open_loop(**kw):
    s = usvtrack.Scenario(controller=OpenLoopParams(**kw)).set("disturbance.kind", "none")
    s = s.set("quantizer.u.kind", "none").set("quantizer.r.kind", "none")
    return s.replace(initial=s.initial.replace(x=0.0, y=0.0, psi=0.0))


def test_rate_limits_hold_per_sample():
    s = _open_loop(tau_u=1.0, tau_r=-0.3)
    s = s.replace(actuator=RateLimitParams(tau_u_rate=0.5, tau_r_rate=0.2, tau_u_max=0.8),
                  simulation=s.simulation.replace(T=5.0, Ts=0.01))
    r = usvtrack.simulate(s)
    Qu, Qr = r["Q_tau_u"], r["Q_tau_r"]
    assert np.abs(np.diff(Qu)).max() <= 0.5 * 0.01 * (1 + 1e-12)
    assert Qu[0] == pytest.approx(0.005) and Qu.max() == 0.8  # ramps, then the magnitude limit
    assert Qr[-1] == pytest.approx(-0.3)  # reached at 0.2/s after 1.5 s
    assert r.summary["saturated_s_u"] > 0


def _gm(seed=3, T=2000.0, Ts=0.1, **kw):
    s = _open_loop()
    gm = GaussMarkovParams(sigma_u=0.02, T_u=10.0, seed=seed, **kw)
    return s.replace(disturbance=gm, simulation=s.simulation.replace(T=T, Ts=Ts))


def test_gauss_markov_statistics():
    """Stationary first-order process: std sigma, autocorrelation exp(-lag/T)."""
    w = usvtrack.simulate(_gm(T=20000.0))["w_u"]
    assert w.std() == pytest.approx(0.02, rel=0.1)
    lag = 100  # 10 s = one time constant
    rho = np.corrcoef(w[:-lag], w[lag:])[0, 1]
    assert rho == pytest.approx(math.exp(-1.0), abs=0.05)
    assert abs(w.mean()) < 0.2 * 0.02


def test_gauss_markov_is_seeded_and_batch_invariant():
    a, b = usvtrack.simulate(_gm(seed=3)), usvtrack.simulate(_gm(seed=3))
    np.testing.assert_array_equal(a["w_u"], b["w_u"])
    assert not np.array_equal(a["w_u"], usvtrack.simulate(_gm(seed=4))["w_u"])
    cases = [_gm(seed=k, T=200.0) for k in range(4)]
    alone = [usvtrack.simulate(c).summary for c in cases]
    batch = usvtrack.simulate_batch(cases, workers=2, chunk_size=1)
    for x, y in zip(alone, batch, strict=True):
        assert x["final_R_e"] == y["final_R_e"] and x["effort_u"] == y["effort_u"]


def test_a_sweep_varies_the_vessel_model_and_the_reference(tmp_path):
    from usvtrack.studies.sweep import open_store, report, run_study

    p = tmp_path / "s.toml"
    p.write_text('[study]\nbase = "paper-I"\n[set]\n"simulation.T" = 5.0\n[[vary]]\n'
                 'field = "vessel.model"\nvalues = ["paper", "cybership2"]\n[[vary]]\n'
                 'field = "reference.kind"\nvalues = ["target", "circle"]\n')
    run_study(p, tmp_path / "o", workers=1, progress=False)
    with open_store(tmp_path / "o") as store:
        df, study = store.frame(), store.study
    assert list(df["vessel.model"]) == ["paper", "paper", "cybership2", "cybership2"]
    for k in range(4):
        cfg = study.case(k)[0]
        assert cfg.component_name("vessel") == df["vessel.model"][k]
        assert cfg.component_name("reference") == df["reference.kind"][k]
        assert usvtrack.simulate(cfg).summary["max_R_n"] == df["max_R_n"][k]
    assert "### By vessel.model" in report(tmp_path / "o").read_text()


@pytest.mark.parametrize("model", list(usvtrack.components()["vessel"]))
def test_a_vessel_drifts_with_the_current(model):
    """No forces and ν(0) = ν_c: the relative velocity is zero, so the vessel moves exactly
    with the current, x(t) = x0 + V_cx t (Fossen 2011, §10.3)."""
    V, beta = 0.2, 1.0
    s = _open_loop().set("vessel.model", model).set("disturbance.kind", "current")
    s = s.replace(disturbance=s.disturbance.replace(V=V, beta=beta),
                  initial=s.initial.replace(u=V * math.cos(beta), v=V * math.sin(beta)),
                  simulation=s.simulation.replace(T=60.0, Ts=0.01))
    r = usvtrack.simulate(s)
    assert r["x"][-1] == pytest.approx(V * math.cos(beta) * 60.0, abs=1e-9)
    assert r["y"][-1] == pytest.approx(V * math.sin(beta) * 60.0, abs=1e-9)
    assert r["V_cx"][0] == pytest.approx(V * math.cos(beta))


@pytest.mark.parametrize("model", list(usvtrack.components()["vessel"]))
def test_a_vessel_at_rest_is_carried_up_to_the_current(model):
    """From rest, damping on the relative velocity accelerates the vessel towards ν_c."""
    s = _open_loop().set("vessel.model", model).set("disturbance.kind", "current")
    s = s.replace(disturbance=s.disturbance.replace(V=0.3, beta=0.0),
                  simulation=s.simulation.replace(T=600.0, Ts=0.05))
    r = usvtrack.simulate(s)
    speed = np.hypot(np.gradient(r["x"], r.t), np.gradient(r["y"], r.t))
    assert speed[-1] == pytest.approx(0.3, rel=0.05) and speed[0] < 0.01


def test_jonswap_waves_carry_the_sea_states_energy():
    """The discretised spectrum holds m0 = Hs^2/16 (to the band's and A_gamma's accuracy), its
    peak is at omega_p, and the mean drift force is K times the elevation's variance."""
    from usvtrack.models.waves import WavesParams, jonswap

    p = WavesParams(Hs=2.0, Tp=8.0, gamma=3.3, K_u=0.05, n=60, seed=5)
    a = p.components()[:, 0]
    m0 = (a * a).sum() / 2
    assert m0 == pytest.approx(2.0 ** 2 / 16, rel=0.05)
    w = np.linspace(0.3, 2.0, 20001)
    assert w[np.argmax(jonswap(w, 2.0, 8.0, 3.3))] == pytest.approx(2 * math.pi / 8.0, rel=0.01)
    s = _open_loop().replace(disturbance=p)
    s = s.replace(simulation=s.simulation.replace(T=4000.0, Ts=0.1))
    r = usvtrack.simulate(s)
    assert r["tau_wu"].mean() == pytest.approx(0.05 * m0, rel=0.1)
    assert (r["tau_wu"] >= 0).all() and r["tau_wr"].max() > 0
    again = usvtrack.simulate(s)
    np.testing.assert_array_equal(r["tau_wu"], again["tau_wu"])
    other = s.replace(disturbance=p.replace(seed=6))
    assert not np.array_equal(r["tau_wu"][:100], usvtrack.simulate(other)["tau_wu"][:100])


@pytest.mark.parametrize(("toml", "field"), [
    ('[reference]\nkind = "waypoints"\npoints = [[0.0, 0.0]]\n', "reference.points"),
    ('[reference]\nkind = "waypoints"\npoints = [[0.0, 0.0], [5.0, 0.0], [5.0, 0.0]]\n',
     "reference.points"),
    ('[disturbance]\nkind = "gauss-markov"\nsigma_u = -0.1\n', "disturbance.sigma_u"),
    ('[disturbance]\nkind = "waves"\nHs = -1.0\n', "disturbance.Hs"),
    ('[vessel]\nmodel = "titanic"\n', "vessel.model"),
    ('[reference]\nkind = "spiral"\n', "reference.kind"),
    ('[vessel]\nmodel = "cybership2"\nm23 = 10.0\n', "vessel.m23"),
    ('[vessel]\nmodel = "otter"\nm23 = 90.0\n', "vessel.m23"),
    ('[link]\nkind = "lossy"\ndelay = -1\n', "link.delay"),
    ('[thruster]\nkind = "otter"\nT_n = -0.1\n', "thruster.T_n"),
])
def test_bad_world_input_is_one_line_exit_2_nothing_created(tmp_path, toml, field):
    """The issue's list of bad inputs: one line naming the field and what is allowed, exit 2,
    no traceback, nothing created."""
    p = tmp_path / "bad.toml"
    p.write_text(toml)
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "usvtrack", "run", str(p), "--out", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"usvtrack: error: {field}"), r.stderr
    assert ("must" in lines[0] or "known:" in lines[0]) and "Traceback" not in r.stderr
    assert not out.exists()


def test_a_constant_sway_force_drifts_a_vessel_at_rest_as_the_closed_form_says():
    """Open loop at zero command, a constant sway force Y on the paper's vessel at rest: with
    the diagonal model, ``m22 v̇ = Y − d22(v) v`` — v rises to the root of d22(v) v = Y, the
    heading and surge stay at 0 (the yaw moment is zero and the Munk moment needs u)."""
    Y = 0.002
    s = usvtrack.paper_scenario("I", quantizer="none").set_all([
        ("controller.name", "open-loop"), ("controller.tau_u", 0.0), ("controller.tau_r", 0.0),
        ("disturbance.kind", "constant"), ("disturbance.tau_wv", Y), ("initial.u", 0.0),
        ("initial.psi", 0.0), ("simulation.T", 400.0), ("simulation.Ts", 0.01)])
    r = usvtrack.simulate(s)
    assert r.status == "ok"
    np.testing.assert_array_equal(r["tau_wv"], Y)
    comp = s.component("vessel")
    v_inf = _root(lambda v: comp.damping_matrix(s.vessel, (0.0, v, 0.0))[1, 1] * v - Y, 0.0, 1.0)
    assert r["v"][-1] == pytest.approx(v_inf, rel=1e-3)
    assert np.abs(r["u"]).max() == 0.0 and np.abs(r["psi"]).max() == 0.0


def _root(f, a, b):
    for _ in range(200):
        m = 0.5 * (a + b)
        a, b = (m, b) if f(m) < 0 else (a, m)
    return 0.5 * (a + b)
