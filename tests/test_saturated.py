"""`saturated`: a bound lost with the forces at their limits is told apart from a divergence;
a store or summary of an earlier version, which called it `infeasible`, reads as `saturated`."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

import usvtrack
from usvtrack.config import preset


def _top_speed(tau_max: float) -> float:
    """The paper vessel's steady surge speed under tau_max: d11(u) u = tau_max (Table 1)."""
    return brentq(lambda u: (0.0358 + 0.0179 * u + 0.00895 * u * u) * u - tau_max, 0.0, 10.0)


def test_a_target_faster_than_the_saturated_vessel_is_lost_saturated():
    """With |tau_u| <= 0.02 the vessel cannot exceed 0.440 m/s, the target runs at 0.5 m/s:
    the distance must eventually grow while the bound shrinks, whatever the law does."""
    s = preset("paper-I").set("actuator.tau_u_max", 0.02)
    assert _top_speed(0.02) < s.reference.U_d
    r = usvtrack.simulate(s, log_every=10)
    m = r.summary
    assert m["status"] == "saturated", m["message"]
    assert "limits gave" in m["message"] and "0.01988" in m["message"]
    assert m["saturated_s_u"] >= 0.9 * m["t_end"]
    assert np.hypot(r["u"], r["v"]).max() <= _top_speed(0.02) + 0.05


def test_a_limit_that_is_never_reached_changes_nothing():
    s = preset("paper-I")
    s = s.replace(simulation=s.simulation.replace(T=60.0))
    free = usvtrack.simulate(s, log_every=100)
    limited = usvtrack.simulate(s.set("actuator.tau_u_max", 1e3), log_every=100)
    assert limited.summary["saturated_s_u"] == 0.0
    assert limited.status == free.status == "ok"
    assert limited.summary["iae"] == free.summary["iae"]


def test_a_runaway_command_far_inside_the_bound_stays_a_divergence():
    """The Otter under the paper's law: the command runs away at R_e = 9 mm (the line-of-sight
    singularity), far inside the bound, with the propellers limiting: not a bound lost
    under saturation."""
    r = usvtrack.simulate(preset("otter-waypoints-gauss-markov"), log_every=100)
    assert r.status == "diverged" and "the command exceeded" in r.summary["message"]
    assert r.summary["failure"]["values"]["R_n"] < 0.1


@pytest.mark.parametrize("name", ["cs2-circle", "cs2-lemniscate-current"])
def test_cybership2_under_the_paper_gains_is_saturated(name):
    r = usvtrack.simulate(preset(name), log_every=100)
    assert r.status == "saturated" and r.summary["saturated_s_u"] > 5.0


def test_the_status_codes_are_kept_and_a_proof_has_its_own():
    """The code of a bound lost under saturation is the one `infeasible` had (stored integer
    codes and the bits stay), and `infeasible` is a distinct status for a proven case."""
    from usvtrack.core.status import LEGACY_LABELS, Status

    assert int(Status.SATURATED) == 5 and Status.SATURATED.label == "saturated"
    assert Status.INFEASIBLE.label == "infeasible" and Status.INFEASIBLE != Status.SATURATED
    assert Status.of_label("infeasible") is Status.SATURATED  # an earlier run's label
    assert Status.of_label("saturated") is Status.SATURATED
    assert LEGACY_LABELS == {"infeasible": "saturated"}


def test_an_earlier_versions_store_and_summary_read_as_saturated(tmp_path):
    """A study store and a run directory written by an earlier version (their status label
    `infeasible`) read back with today's label."""
    import json
    import sqlite3

    from usvtrack.sim.result import Result
    from usvtrack.studies.study import loads_study
    from usvtrack.studies.sweep import open_store, run_study

    text = ('[study]\nname = "old"\nbase = "paper-I"\nseed = 1\n[set]\n'
            '"simulation.T" = 30.0\n"actuator.tau_u_max" = 0.3\n"actuator.tau_r_max" = 0.1\n'
            '"performance.l" = 0.5\n[[vary]]\nfield = "initial.x"\nvalues = [-5.0, -4.0]\n')
    run_study(loads_study(text), tmp_path / "s", workers=1, progress=False)
    with open_store(tmp_path / "s") as store:
        now = list(store.frame()["status"])
    assert "saturated" in now
    with sqlite3.connect(tmp_path / "s" / "results.sqlite") as db:  # as 0.2 wrote it
        db.execute("UPDATE cases SET status = 'infeasible' WHERE status = 'saturated'")
    with open_store(tmp_path / "s") as store:
        assert list(store.frame()["status"]) == now
    s = usvtrack.paper_scenario("I").set_all([("simulation.T", 30.0), ("actuator.tau_u_max", 0.3),
                                              ("actuator.tau_r_max", 0.1), ("performance.l", 0.5)])
    r = usvtrack.simulate(s)
    assert r.status == "saturated"
    r.save(tmp_path / "run", every=100)
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    summary["status"] = "infeasible"
    (tmp_path / "run" / "summary.json").write_text(json.dumps(summary))
    assert Result.load(tmp_path / "run").status == "saturated"
