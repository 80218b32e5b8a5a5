"""The pure-Python reference of benchmarks/ and the compiled kernel agree on a short horizon."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import usvtrack

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from reference import simulate_reference  # noqa: E402


@pytest.mark.parametrize("which, quantizer", [("I", "hlq"), ("IV", "hlq"), ("II", "none")])
def test_reference_agrees_with_kernel(which, quantizer):
    cfg = usvtrack.paper_scenario(which, quantizer=quantizer)
    cfg = cfg.replace(simulation=cfg.simulation.replace(T=3.0))
    ref, rows = simulate_reference(cfg)
    res = usvtrack.simulate(cfg)
    assert ref["status"] == res.status == "ok"
    assert ref["samples"] == res.summary["samples"] == 3001
    # Both are exact to rounding, but not the same roundings (the kernel rotates stage angles,
    # sums the RBF in closed form, reads cos ψ_r off x_e/R_e, ...). A quantizer threshold met at
    # the last bit can then differ for a sample, so the agreement is to ~1e-8 after a few seconds,
    # not to the bit.
    for name in ("x", "y", "psi", "u", "v", "r", "R_e", "lambda1_hat", "lambda2_hat",
                 "beta1_hat", "D2_hat"):
        got = res[name]
        want = np.array([row[name] for row in rows])
        np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-9, err_msg=name)
    for name in ("tau_u", "tau_r"):
        got, want = res[name], np.array([row[name] for row in rows])
        np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-7, err_msg=name)
    # the quantized commands take the same levels at (almost) every sample
    for name in ("Q_tau_u", "Q_tau_r"):
        got, want = res[name], np.array([row[name] for row in rows])
        assert np.mean(np.isclose(got, want, rtol=1e-9, atol=0)) > 0.999, name
    assert abs(ref["max_R_n"] - res.summary["max_R_n"]) < 1e-9
