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
                               eps1=0.001, eps2=0.001)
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
