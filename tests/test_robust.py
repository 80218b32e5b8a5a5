"""The robust variant: the paper's four scenarios and the Monte Carlo keep the bound."""

from __future__ import annotations

import numpy as np
import pytest

import usvtrack
from usvtrack import ConfigError
from usvtrack.control.paper import RobustControllerParams
from usvtrack.studies.montecarlo import study_text
from usvtrack.studies.study import loads_study


@pytest.mark.parametrize("which", ["I", "II", "III", "IV"])
def test_robust_scenarios_keep_the_bound(which, paper_run):
    r = usvtrack.simulate(usvtrack.paper_scenario(f"robust-{which}"))
    assert r.status == "ok" and r.config.controller_name == "robust"
    assert r.summary["max_R_n"] < 0.6
    assert np.isfinite(r._data).all()
    if which in ("I", "III"):  # where the paper's law works, track no worse
        assert r.summary["rms_R_e_last_50s"] <= paper_run(which).summary["rms_R_e_last_50s"]


def test_all_switches_off_is_the_paper_law(paper_run):
    s = usvtrack.paper_scenario("robust-II")
    off = s.controller.replace(standoff=0.0, cos_eps=0.0, crab=0.0, projection=0.0,
                               slope_max=0.0, eps1=0.001, eps2=0.001)
    r = usvtrack.simulate(s.replace(controller=off))
    paper = paper_run("II").summary
    assert {k: v for k, v in r.summary.items() if k not in ("scenario", "controller")} == \
        {k: v for k, v in paper.items() if k not in ("scenario", "controller")}


@pytest.mark.parametrize("change", [dict(crab=0.0), dict(projection=0.0)])
def test_each_essential_switch_matters(change):
    """Without the sideslip-aware yaw reference or the projected lambda laws, the failure modes
    come back on the paper's own Scenario IV or in the Monte Carlo sample below."""
    s = usvtrack.paper_scenario("robust-IV")
    if change == dict(projection=0.0):
        assert not usvtrack.simulate(s.replace(controller=s.controller.replace(**change))).ok
        return
    st = loads_study(study_text("facing", base="robust-I"))
    cfgs = [st.case(k)[0] for k in range(60)]
    cfgs = [c.replace(controller=c.controller.replace(**change)) for c in cfgs]
    res = usvtrack.simulate_batch(cfgs, workers=2)
    assert any(x["status"] != "ok" for x in res)


def _mc_sample(n):
    out = []
    for half in ("facing", "any-heading"):
        st = loads_study(study_text(half, base="robust-I"))
        out += [st.case(k)[0] for k in range(n)]
    return out


def test_robust_monte_carlo_sample():
    res = usvtrack.simulate_batch(_mc_sample(40), workers=2)
    assert all(x["status"] == "ok" for x in res), [x["message"] for x in res if x["status"] != "ok"]
    assert max(x["max_R_n"] for x in res) < 1.0
    assert max(x["rms_R_e_last_50s"] for x in res) < 0.008


@pytest.mark.slow
def test_robust_monte_carlo_1000():
    res = usvtrack.simulate_batch(_mc_sample(500))
    assert len(res) == 1000 and all(x["status"] == "ok" for x in res)


def test_robust_parameters_are_validated():
    with pytest.raises(ConfigError, match="controller.lambda_hi"):
        RobustControllerParams(lambda_lo=1.5, lambda_hi=1.2, lambda1_hat0=1.3, lambda2_hat0=1.3)
    with pytest.raises(ConfigError, match="controller.lambda1_hat0"):
        RobustControllerParams(lambda1_hat0=0.5)
    text = usvtrack.dumps(usvtrack.paper_scenario("robust-I"))
    assert 'name = "robust"' in text and "crab = 1.0" in text
    assert usvtrack.loads(text) == usvtrack.paper_scenario("robust-I")
    with pytest.raises(ConfigError, match="controller.crab"):
        usvtrack.loads('[controller]\nname = "paper"\ncrab = 1.0\n')


# ---- holding the stress study (docs/robust.md, "Holding the stress study") -------------------
#: the switches added to hold the stress study; all off: the variant of commit 2ab3de9
NEW_OFF = dict(slope_max=0.0, lambda_leak=0.0, inner_barrier=0.0, los_slope_max=0.0)
#: robust-I with the new switches off, to the bit, since the kernels' elementary functions are
#: usvtrack.core.vmath's (pinned at that change, when the test below still held with libm's)
ROBUST_I_BEFORE = {"max_R_n": 0.25003881406304407, "rms_R_e_last_50s": 0.0063587597014974385,
                   "final_R_e": 0.006962307368579408, "transmissions_u": 4002,
                   "transmissions_r": 17063, "effort_u": 18.43105341433052,
                   "effort_r": 0.8000971876977311}
#: the same run under the variant of commit 2ab3de9 (before the new switches), libm's functions
ROBUST_I_LIBM = {"max_R_n": 0.25003881406304407, "rms_R_e_last_50s": 0.006358745145323623,
                 "final_R_e": 0.006962093995582704, "transmissions_u": 3998,
                 "transmissions_r": 17032, "effort_u": 18.43105345701308,
                 "effort_r": 0.800098594945634}


def test_new_switches_off_restore_the_previous_variant():
    s = usvtrack.paper_scenario("robust-I")
    r = usvtrack.simulate(s.replace(controller=s.controller.replace(**NEW_OFF)))
    assert {k: r.summary[k] for k in ROBUST_I_BEFORE} == ROBUST_I_BEFORE
    # the last bits of the elementary functions move the run by no more than rounding does:
    # the errors agree to 1e-4, the transmission counts (events at thresholds) to 0.5 %
    for k, v in ROBUST_I_LIBM.items():
        assert r.summary[k] == pytest.approx(v, rel=5e-3 if "trans" in k else 1e-4), k


@pytest.mark.parametrize("switch", sorted(NEW_OFF))
def test_each_new_switch_alone_on_robust_I(switch):
    """Each new switch alone (the others off) on robust-I. ``lambda_leak`` and
    ``inner_barrier`` change the run; ``slope_max`` (Ts G stays below 1 at Ts = 0.001 s) and
    ``los_slope_max`` (Ts U_d/0.5 = 1 mm < 5 mm) do not act there and leave it to the bit —
    the tests below show them acting at Ts = 0.01 s."""
    s = usvtrack.paper_scenario("robust-I")
    only = dict(NEW_OFF, **{switch: getattr(RobustControllerParams(), switch)})
    r = usvtrack.simulate(s.replace(controller=s.controller.replace(**only)))
    assert r.ok
    same = {k: r.summary[k] for k in ROBUST_I_BEFORE} == ROBUST_I_BEFORE
    assert same == (switch in ("slope_max", "los_slope_max"))


def _stress_case(family, k, **change):
    from pathlib import Path
    text = (Path(__file__).parents[1] / "examples" / "stress" / f"{family}.toml").read_text()
    c = loads_study(text).case(k)[0]
    return c.replace(controller=c.controller.replace(**change))


def _sampled_slope(r, c, eps):
    """Ts G of the surge channel, G = lambda1_hat (k2 + (beta1^2 h^2 + D1^2 + eta_t^2)/sqrt(eps))
    (the slope of (31)-(33) at u_e = 0), along the run."""
    w = (r["beta1_hat"] ** 2 * r["h"] ** 2 + r["D1_hat"] ** 2 + r["eta_t"] ** 2)
    return c.simulation.Ts * r["lambda1_hat"] * (c.controller.k2 + w / np.sqrt(eps))


def _alternation(x):
    """Share of samples at which x changes sign."""
    return float(np.mean(np.sign(x[1:]) != np.sign(x[:-1])))


def test_slope_bound_holds_the_coarse_sample_case():
    """``ts-0.01`` case c000001 (k_d = 0.043, Ts = 0.01 s): the previous variant diverged at 84 s
    with u_e flipping sign at every sample. The slope the old ε1 would give, Ts G, passes 2 for a
    third of the run, yet u_e does not alternate; λ̂1 leaks back to λ̂1(0) = 1. With
    ``slope_max = 0`` alone, λ̂1 ratchets to λ_hi and the run diverges."""
    c = _stress_case("ts-0.01", 1)
    r = usvtrack.simulate(c)
    assert r.status == "ok"
    raw = _sampled_slope(r, c, c.controller.eps1)
    assert np.mean(raw > 2.0) > 0.2  # the paper's ε1 would be unstable here (Ts G > 2)
    t = r.t
    assert _alternation(r["u_e"][t > t[-1] - 100.0]) < 0.02
    assert r["lambda1_hat"][-1] < 1.01 and r["lambda1_hat"].max() < 1.5
    off = usvtrack.simulate(_stress_case("ts-0.01", 1, slope_max=0.0))
    assert off.status == "diverged" and off["lambda1_hat"][-1] == c.controller.lambda_hi


def test_inner_barrier_keeps_the_coarse_quantizer_case_off_the_target():
    """``quantizer`` case c000027 (surge τ_min = 0.135, k_d = 0.040): the needed braking force
    lies in the HLQ's dead zone and R_e fell through the 5 mm standoff to 13 µm (the previous
    variant diverged at 124.6 s). The barrier k1 (R_t − R_t,ref²/R_t) in (22) keeps R_e above a
    millimetre; without it R_e comes within micrometres of the line-of-sight singularity."""
    r = usvtrack.simulate(_stress_case("quantizer", 27))
    assert r.status == "ok" and r["R_e"][r.t > 20.0].min() > 0.001
    off = usvtrack.simulate(_stress_case("quantizer", 27, inner_barrier=0.0))
    assert off["R_e"][off.t > 20.0].min() < 1e-4


def test_los_standoff_scales_with_the_sample_time():
    """``los_slope_max``: the standoff becomes Ts U_d/los_slope_max where that exceeds it — 10 mm
    at Ts = 0.01 s and U_d = 0.5 m/s — so the vessel rests further out than without it."""
    c = _stress_case("ts-0.01", 1)
    r = usvtrack.simulate(c.replace(simulation=c.simulation.replace(T=120.0)))
    t = r.t
    off = usvtrack.simulate(c.replace(simulation=c.simulation.replace(T=120.0),
                                      controller=c.controller.replace(los_slope_max=0.0)))
    assert np.median(r["R_e"][t > 60.0]) > np.median(off["R_e"][off.t > 60.0])
