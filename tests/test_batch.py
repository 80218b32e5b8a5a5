"""Batches: the same numbers as single runs, whatever the workers or chunking, in input order."""

from __future__ import annotations

import numpy as np
import pytest

import usvtrack
from usvtrack import ConfigError
from usvtrack.control.quantizer import HysteresisLogQuantizer, NoQuantizer


def _cases(n=12, T=3.0):
    rng = np.random.default_rng(7)
    out = []
    for i in range(n):
        base = usvtrack.paper_scenario("II" if i % 3 else "I")
        q = (HysteresisLogQuantizer(delta=float(rng.uniform(0.005, 0.2)),
                                    tau_min=float(rng.uniform(0.001, 0.02)))
             if i % 4 else NoQuantizer())
        out.append(base.replace(
            name=f"case-{i}",
            initial=base.initial.replace(x=float(rng.uniform(-8, -2)),
                                         psi=float(rng.uniform(0, 0.9))),
            disturbance=base.disturbance.replace(k_d=float(rng.uniform(0, 0.05))),
            quantizer_u=q, quantizer_r=q,
            simulation=base.simulation.replace(T=T)))
    # one case that fails at once: facing away from the target makes (22) singular
    bad = out[0].replace(name="singular", initial=out[0].initial.replace(
        psi=float(np.arctan2(5.0, out[0].target.x_d0 - out[0].initial.x)) - np.pi / 2))
    return out + [bad]


def test_batch_equals_single_runs_to_the_bit():
    cfgs = _cases()
    batch = usvtrack.simulate_batch(cfgs, workers=1)
    assert [s["scenario"] for s in batch] == [c.name for c in cfgs]
    for i, (cfg, s) in enumerate(zip(cfgs, batch, strict=True)):
        assert s == {**usvtrack.simulate(cfg).summary, "case": i, "changed": s["changed"]}
    assert batch[-1]["status"] == "singular"


def test_results_do_not_depend_on_workers_or_chunks():
    cfgs = _cases()
    one = usvtrack.simulate_batch(cfgs, workers=1)
    two = usvtrack.simulate_batch(cfgs, workers=2, chunk_size=3)
    odd = usvtrack.simulate_batch(iter(cfgs), workers=2, chunk_size=5)
    assert one == two == odd


def test_keep_timeseries_returns_results():
    cfgs = _cases(3)
    kept = usvtrack.simulate_batch(cfgs, workers=2, keep_timeseries=True, log_every=10)
    for cfg, r in zip(cfgs, kept, strict=True):
        alone = usvtrack.simulate(cfg, log_every=10)
        assert r.summary == alone.summary
        np.testing.assert_array_equal(r["R_e"], alone["R_e"])


def test_structure_must_match():
    cfgs = _cases(2)
    other = cfgs[1].replace(simulation=cfgs[1].simulation.replace(T=4.0))
    with pytest.raises(ConfigError, match=r"configs\[1\]\.simulation"):
        usvtrack.simulate_batch([cfgs[0], other], workers=1)
    with pytest.raises(ConfigError, match="Scenario"):
        usvtrack.simulate_batch([cfgs[0], "paper-I"], workers=1)


def test_summary_has_the_summary_json_keys():
    from usvtrack.sim.metrics import SUMMARY_KEYS

    s = usvtrack.simulate_batch(_cases(1), workers=1)[0]
    assert tuple(s) == SUMMARY_KEYS + ("case", "changed")


def test_a_batch_summary_names_its_case_and_what_it_changed():
    """Each summary carries its index and the fields (with values) where its case differs from
    the first: read back from the scenarios, not from the batch."""
    base = usvtrack.paper_scenario("I")
    base = base.replace(simulation=base.simulation.replace(T=0.5))
    cases = [base, base.set("initial.x", -4.0),
             base.set_all([("initial.x", -3.0), ("disturbance.k_d", 0.03)]),
             base.set("quantizer.u.kind", "none")]
    got = usvtrack.simulate_batch(cases, workers=2, chunk_size=1)
    assert [s["case"] for s in got] == [0, 1, 2, 3]
    assert got[0]["changed"] == {}
    assert got[1]["changed"] == {"initial.x": -4.0}
    assert got[2]["changed"] == {"initial.x": -3.0, "disturbance.k_d": 0.03}
    changed = got[3]["changed"]
    assert changed["quantizer.u.kind"] == "none"
    for path, value in changed.items():
        if not path.endswith(".kind"):  # the HLQ's keys, gone with it
            assert value is None and path.startswith("quantizer.u."), path
