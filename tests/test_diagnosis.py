"""Where the paper's law fails (examples/failure-*.toml), the mechanisms, fair comparisons and
actuator limits."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import usvtrack
from usvtrack.sim.metrics import failure_mechanism, required_surge_thrust
from usvtrack.studies.compare import VARIANTS, variant

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_overtaking_example(paper_run):
    """(11), (45): the vessel runs onto the target and past it; the LOS rate blows up."""
    r = usvtrack.simulate(usvtrack.load_config(EXAMPLES / "failure-overtaking.toml"))
    assert r.summary == paper_run("II").summary | {"scenario": "failure-overtaking"}
    m = failure_mechanism(r)
    assert m["R_e_min"] < 1e-3 and m["t_overtake"] is not None
    assert m["max_abs_psi_r_dot"] > 100.0
    assert r.summary["max_R_n"] < 1.0  # the bound itself was never the problem


def test_braking_need_separates_I_from_II(paper_run):
    """A steady surge force needs u_e of its sign ((31)-(33) are proportional): where the force
    that holds speed turns negative (II), R_t = u_e cos(psi_e)/k1 has no admissible rest point."""
    for which, ok in (("I", True), ("III", True), ("II", False), ("IV", False)):
        r = paper_run(which)
        w = (r.t >= 10.0) & (r.t <= r.summary["t_end"] - 2.0)
        assert bool(required_surge_thrust(r)[w].min() > 0.0) is ok, which
        if ok:  # and R_t rests at u_e cos(psi_e)/k1 (23)
            last = r.t >= 150.0
            R_t = np.tan(0.5 * np.pi * r["R_n"][last])
            rest = r["u_e"][last] * np.cos(r["psi_e"][last]) / r.config.controller.k1
            np.testing.assert_allclose(R_t.mean(), rest.mean(), rtol=0.05)


def test_leakage_sets_lambda_hat_far_below_lambda(paper_run):
    """(36): with c6 = 5 the estimate rests at <u_e tau_u*>/c6, ~400 times below 1/(1-delta)."""
    r = paper_run("I")
    assert usvtrack.load_config(EXAMPLES / "leakage.toml").replace(
        name="paper-I", description=r.config.description) == r.config
    last = r.t >= 180.0
    c6 = r.config.controller.c6
    eq = np.mean(r["u_e"][last] * r["tau_u_star"][last]) / c6
    lam = r["lambda1_hat"][last].mean()
    assert lam == pytest.approx(eq, rel=0.05)
    assert lam < 0.01 < 1.0 / (1.0 - r.config.quantizer_u.delta)


@pytest.mark.parametrize("change, ok", [({"c5": 0.0}, False), ("no-disturbance", True)])
def test_counterfactuals_of_scenario_II(change, ok):
    base = usvtrack.paper_scenario("II")
    if change == "no-disturbance":
        s = base.replace(disturbance=base.disturbance.replace(k_d=0.0))
    else:
        s = base.replace(controller=base.controller.replace(**change))
    r = usvtrack.simulate(s)
    assert r.ok is ok
    if not ok:  # holding lambda1_hat at 1 delays the failure but does not prevent it
        assert r.summary["t_end"] > 50.0 and failure_mechanism(r)["R_e_min"] < 1e-3


def test_orbit_example():
    """Bow on the target while sliding sideways: psi_r_dot ~ -v/R_e, the yaw law (45) follows
    it, and the vessel spins up until R_e leaves the shrinking funnel. Not an overtaking."""
    r = usvtrack.simulate(usvtrack.load_config(EXAMPLES / "failure-orbit.toml"))
    assert r.status == "pp_violated"
    m = failure_mechanism(r)
    assert m["R_e_min"] > 0.1 and m["t_overtake"] is None
    before = (r.t > r.summary["t_end"] - 12.0) & (r.t < r.summary["t_end"] - 2.0)
    assert np.abs(r["v"][before]).max() > 0.5
    assert np.abs(r["r"][before]).max() > 2.0
    np.testing.assert_allclose(r["r"][before], r["psi_r_dot"][before], atol=1.0)


def test_target_astern_recovers():
    """Starting with the target dead astern is not a failure by itself: (22) reverses, the
    vessel turns through psi_e = pi/2 between samples and recovers."""
    r = usvtrack.simulate(usvtrack.load_config(EXAMPLES / "target-astern.toml"))
    assert abs(abs(r["psi_e"][0]) - math.pi) < 1e-9
    assert r.ok and r.summary["rms_R_e_last_50s"] < 0.01


def test_perpendicular_example():
    r = usvtrack.simulate(usvtrack.load_config(EXAMPLES / "failure-perpendicular.toml"))
    assert r.status == "singular" and r.summary["samples"] == 0
    assert r.summary["failure"]["equation"] == "(22)"


def test_no_ppc_variant_is_not_stopped_by_the_bound():
    base = usvtrack.paper_scenario("I")
    base = base.replace(simulation=base.simulation.replace(T=30.0))
    r = usvtrack.simulate(variant(base, "no-ppc"))
    assert r.ok and r.summary["max_R_n"] > 1.0
    # ... and its law is (22) with R_t -> R_e, Gamma_R -> 1
    assert np.allclose(r["R_t"], r["R_e"])


def test_known_quantizer_variant():
    base = usvtrack.paper_scenario("I")
    s = variant(base, "known-quantizer")
    assert s.controller.c5 == s.controller.c11 == 0.0
    assert s.controller.lambda1_hat0 == pytest.approx(1 / 0.99)
    r = usvtrack.simulate(s.replace(simulation=s.simulation.replace(T=5.0)))
    assert np.all(r["lambda1_hat"] == s.controller.lambda1_hat0)


def test_actuator_saturation():
    base = usvtrack.paper_scenario("I")
    s = base.replace(actuator=base.actuator.replace(tau_u_max=0.5, tau_r_max=0.2),
                     simulation=base.simulation.replace(T=20.0))
    r = usvtrack.simulate(s)
    delta = s.quantizer_u.delta
    assert np.abs(r["Q_tau_u"]).max() <= 0.5 * (1 + delta)
    assert np.abs(r["Q_tau_r"]).max() <= 0.2 * (1 + delta)
    assert r.summary["saturated_s_u"] > 0.0 and r.summary["saturated_s_r"] > 0.0
    free = usvtrack.simulate(base.replace(simulation=base.simulation.replace(T=20.0)))
    assert free.summary["saturated_s_u"] == 0.0 and np.abs(free["tau_u"]).max() > 0.5
    text = usvtrack.dumps(base)
    assert "tau_u_max = inf" in text and usvtrack.loads(text) == base


def test_compare_command(tmp_path):
    cfg = tmp_path / "s.toml"
    cfg.write_text(usvtrack.dumps(usvtrack.paper_scenario("I")).replace("T = 200.0", "T = 10.0"))
    out = tmp_path / "cmp"
    r = subprocess.run([sys.executable, "-m", "usvtrack", "compare", str(cfg), "--out", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    table = (out / "compare.md").read_text()
    for name in VARIANTS:
        assert f"| {name} |" in table
        assert json.loads((out / name / "summary.json").read_text())["scenario"] == name
    assert (out / "compare_R_e.png").exists() and (out / "compare.csv").exists()
    bad = subprocess.run([sys.executable, "-m", "usvtrack", "compare", str(cfg), "--out",
                          str(tmp_path / "x"), "--variants", "paper,robust9"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "robust9" in bad.stderr
    assert not (tmp_path / "x").exists()


def test_polar_heading_in_study_is_relative_to_line_of_sight():
    from usvtrack.studies.study import loads_study

    s = loads_study('[study]\nbase = "paper-I"\nseed = 1\n[[vary]]\n'
                    'polar = { distance = [5.0, 5.0], heading = [0.3, 0.3] }\n')
    cfg, v, _ = s.case(0)
    los = math.atan2(cfg.target.y_d0 - cfg.initial.y, cfg.target.x_d0 - cfg.initial.x)
    assert cfg.initial.psi - los == pytest.approx(0.3)


def test_heading_crossing_example():
    """psi_e carried through pi/2 between two samples: (22) near-singular, the run diverges."""
    r = usvtrack.simulate(usvtrack.load_config(EXAMPLES / "failure-heading-crossing.toml"))
    assert r.status == "diverged" and r.summary["t_end"] < 0.1
    assert "(22) divides by it" in r.message
    assert abs(math.cos(r.summary["failure"]["values"]["psi_e"])) < 0.05
