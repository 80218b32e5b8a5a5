"""The closed loop: state-machine formulation equals the compiled loop, determinism, guarded
failures (bound crossed, singular command, divergence) and Scenario I's headline behaviour."""

from __future__ import annotations

import math

import numpy as np
import pytest

import usvtrack
from usvtrack.control.quantizer import HysteresisLogQuantizer, quantizer_init, quantizer_step
from usvtrack.models.disturbance import sinusoid_stages
from usvtrack.sim.compose import loop_module
from usvtrack.sim.machine import ControllerMachine
from usvtrack.sim.simulate import kernel_args


def _short(which="I", T=2.0, **sim):
    s = usvtrack.paper_scenario(which)
    return s.replace(simulation=s.simulation.replace(T=T, **sim))


def test_state_machine_loop_equals_compiled_loop():
    """A Python loop over the controller's init/step (as a state machine), the quantizers and
    rk4_step reproduces the compiled simulation bit for bit."""
    cfg = _short(T=1.5)
    res = usvtrack.simulate(cfg)
    ctrl = ControllerMachine(cfg)
    case = kernel_args(cfg).case
    rk4_step = loop_module(cfg).rk4_step
    xs = case.eta_nu0 + cfg.eta_d0
    P = case.parts
    pqu, pqr = P.quantizer_u, P.quantizer_r
    Ts = cfg.simulation.Ts
    cs = ctrl.init(0.0, xs)
    qs_u, qs_r = quantizer_init(pqu), quantizer_init(pqr)
    for k in range(len(res)):
        t = k * Ts
        assert res["x"][k] == xs[0] and res["r"][k] == xs[5]
        assert res["lambda1_hat"][k] == cs[4] and res["u_c"][k] == cs[0]
        (tau_u, tau_r), nxt, sig, status = ctrl.step(t, Ts, xs, cs)
        assert status == "ok"
        assert res["tau_u"][k] == tau_u and res["tau_r"][k] == tau_r
        assert res["R_t"][k] == sig["R_t"] and res["psi_e"][k] == sig["psi_e"]
        Qu, qs_u = quantizer_step(tau_u, qs_u, pqu)
        Qr, qs_r = quantizer_step(tau_r, qs_r, pqr)
        assert res["Q_tau_u"][k] == Qu and res["Q_tau_r"][k] == Qr
        xs = rk4_step(t, Ts, xs, (Qu, 0.0, Qr), sinusoid_stages(t, Ts, (), P.disturbance),
                      P.vessel, P.reference)
        cs = nxt


def test_same_inputs_same_bits():
    a = usvtrack.simulate(_short(T=5.0))
    b = usvtrack.simulate(_short(T=5.0))
    assert a.summary == b.summary
    for n in a.names:
        np.testing.assert_array_equal(a[n], b[n])


def test_log_every_thins_record_not_metrics():
    full = usvtrack.simulate(_short(T=5.0))
    thin = usvtrack.simulate(_short(T=5.0), log_every=7)
    assert len(thin) == 5000 // 7 + 1
    np.testing.assert_array_equal(thin["R_e"], full["R_e"][::7])
    for key in ("max_R_n", "transmissions_u", "transmissions_r", "samples", "status"):
        assert thin.summary[key] == full.summary[key]


def test_initial_filter_state_is_virtual_control():
    r = usvtrack.simulate(_short(T=0.01))
    assert r["u_c"][0] == r["alpha_u"][0]  # (24): u_c(0) = alpha_u(0)
    assert r["r_c"][0] == r["alpha_r"][0]  # (47)
    assert r["lambda1_hat"][0] == 1.0 and r["beta1_hat"][0] == 0.0


def test_bound_violation_is_reported_never_nan():
    """Thrusters that never fire (every command quantizes to 0) under a shrinking bound: status
    pp_violated at the sample where R_n reaches 1, with every recorded value finite."""
    s = usvtrack.paper_scenario("III")
    dead = HysteresisLogQuantizer(tau_min=1e300)
    s = s.replace(performance=s.performance.replace(b0=15.0), quantizer_u=dead, quantizer_r=dead,
                  simulation=s.simulation.replace(T=20.0, divergence_bound=1e308))
    r = usvtrack.simulate(s)
    assert r.status == "pp_violated"
    assert "(17)" in r.message and "R_n" in r.message
    assert r.summary["max_R_n"] >= 1.0
    assert r.summary["failure"]["equation"] == "(16)-(17)"
    assert len(r) == r.summary["samples"] and len(r) > 0
    assert np.isfinite(r._data).all()
    assert np.all(r["R_n"] < 1.0)
    assert r.summary["t_end"] < 20.0


def test_singular_command_is_reported():
    """Facing away from the target (ψ_e = π/2 at t = 0) makes (22) divide by cos ψ_e = 0."""
    s = usvtrack.paper_scenario("I")
    ang = math.atan2(0.0 - (-5.0), 0.5 - (-5.0))
    s = s.replace(initial=s.initial.replace(psi=ang - math.pi / 2))
    r = usvtrack.simulate(s)
    assert r.status == "singular"
    assert "(22)" in r.message
    assert r.summary["samples"] == 0 and len(r) == 0


def test_divergence_is_reported_with_data_kept(paper_run):
    r = paper_run("II")
    assert r.status == "diverged"
    assert len(r) == r.summary["samples"] > 30000
    assert np.isfinite(r._data).all()
    assert r.summary["rms_R_e_last_50s"] is None


def test_scenario_I_headline(paper_run):
    """Scenario I reproduces the paper: bounded, R_e inside b1 throughout, R_e settling well
    inside b∞ = 0.05, and the HLQ cutting transmissions far below one per sample."""
    r = paper_run("I")
    s = r.summary
    assert s["status"] == "ok" and s["t_end"] == pytest.approx(200.0)
    assert s["samples"] == 200001
    assert s["max_R_n"] < 1.0
    assert np.all(r["R_e"] < r["b1"])
    assert s["rms_R_e_last_50s"] < 0.05
    assert s["transmissions_per_s_u"] < 50 and s["transmissions_per_s_r"] < 200
    for name, est in list(r.controller_state().items())[2:]:
        assert np.isfinite(est).all() and np.abs(est).max() < 100, name
    # the comparison run without quantization sends every sample
    n = paper_run("I", "none").summary
    assert n["status"] == "ok" and n["transmissions_u"] > 0.99 * n["samples"]


def test_scenario_II_fails_at_the_target(paper_run):
    """The documented failure: the vessel runs onto the target (R_e → 0), where ψ_r (11) is
    singular; the bound R_n < 1 itself holds until then."""
    r = paper_run("II")
    assert r.status != "ok"
    assert r["R_e"].min() < 1e-3
    assert r.summary["max_R_n"] < 1.0
    assert np.abs(r["psi_r_dot"]).max() > 10.0
