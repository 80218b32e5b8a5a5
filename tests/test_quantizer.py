"""The HLQ (SPEC.md §7): output set, Lemma 1, hysteresis, multi-level jumps, sign changes, and
agreement with a naive one-level-at-a-time relay written straight from the table."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from usvtrack import ConfigError, quantize
from usvtrack.control.quantizer import (
    HysteresisLogQuantizer,
    LogQuantizer,
    NoQuantizer,
    transmissions,
)

deltas = st.floats(0.005, 0.5)
tau_mins = st.floats(1e-4, 0.1)
signals = st.lists(st.floats(-50.0, 50.0, allow_nan=False), min_size=1, max_size=200)


def reference_hlq(samples, delta, tau_min):
    """SPEC.md §7's table read as a relay staircase, one level per loop turn."""

    def tau(i):
        return tau_min * ((1.0 + delta) / (1.0 - delta)) ** (i - 1)

    def level(k):
        i = (k + 1) // 2
        return tau(i) if k % 2 else tau(i) * (1.0 + delta)

    def up(k):  # rising threshold of level k
        i = (k + 1) // 2
        return tau(i) if k % 2 else tau(i) / (1.0 - delta)

    def leaves_down(k, a):  # falling threshold of level k
        i = (k + 1) // 2
        if k == 1:
            return a < tau_min / (1.0 + delta)
        return a <= (tau(i) / (1.0 + delta) if k % 2 else tau(i))

    k, s, out = 0, 1, []
    for x in samples:
        a, sg = abs(x), (x > 0) - (x < 0)
        if k > 0 and sg != 0 and sg != s:
            k = 0
        if k == 0 and sg != 0:
            s = sg
        while a > up(k + 1):
            k += 1
        while k >= 1 and leaves_down(k, a):
            k -= 1
        out.append(s * level(k) if k else 0.0)
    return np.array(out)


@settings(max_examples=300, deadline=None)
@given(signals, deltas, tau_mins)
def test_agrees_with_naive_relay(xs, delta, tau_min):
    q = quantize(np.array(xs), delta, tau_min)
    ref = reference_hlq(xs, delta, tau_min)
    np.testing.assert_allclose(q, ref, rtol=1e-12, atol=0.0)


@settings(max_examples=300, deadline=None)
@given(signals, deltas, tau_mins)
def test_lemma1_bounds(xs, delta, tau_min):
    """(5)-(6): Q = κ τ − E with 1−δ ≤ κ ≤ 1+δ (Q ≠ 0) and |E| ≤ τ_min (Q = 0)."""
    x = np.array(xs)
    q = quantize(x, delta, tau_min)
    nz = q != 0
    kappa = q[nz] / x[nz]
    assert np.all(kappa >= (1 - delta) * (1 - 1e-12))
    assert np.all(kappa <= (1 + delta) * (1 + 1e-12))
    assert np.all(np.abs(x[~nz]) <= tau_min)
    assert np.all(np.sign(q[nz]) == np.sign(x[nz]))


@settings(max_examples=200, deadline=None)
@given(signals, deltas, tau_mins)
def test_output_set(xs, delta, tau_min):
    """Every output is in U = {0, ±τ_i, ±τ_i(1+δ)} exactly."""
    hq = HysteresisLogQuantizer(delta=delta, tau_min=tau_min)
    q = hq.run(np.array(xs))
    top = max(np.abs(q).max(), tau_min)
    n = 2 * (int(math.log(top / tau_min) / math.log((1 + delta) / (1 - delta))) + 3)
    levels = hq.levels(n)
    assert levels[-1] > top
    assert np.all(np.isin(np.abs(q[q != 0]), levels))


def test_levels_follow_spec():
    hq = HysteresisLogQuantizer(delta=0.2, tau_min=1.0)
    rho = 0.8 / 1.2
    L = hq.levels(6)
    np.testing.assert_allclose(L, [1.0, 1.2, 1 / rho, 1.2 / rho, rho**-2, 1.2 * rho**-2])
    # τ_i (1+δ)/(1−δ) = τ_(i+1)
    np.testing.assert_allclose(L[1] / (1 - 0.2), L[2])


def test_hysteresis_holds_inside_band():
    d, tm = 0.1, 1.0
    # rise into level τ_1(1+δ) (a > τ_1/(1−δ) = 1.111…), then fall back inside its band
    q = quantize([1.15, 1.12, 1.05, 1.0001], d, tm)
    np.testing.assert_allclose(q, [1.1, 1.1, 1.1, 1.1])
    # falling below τ_1 = 1 leaves it: output τ_1 = 1
    assert quantize([1.15, 0.99], d, tm)[-1] == 1.0
    # and τ_1 holds down to τ_min/(1+δ) = 0.909…, then 0
    np.testing.assert_allclose(quantize([1.15, 0.95, 0.91, 0.9], d, tm), [1.1, 1.0, 1.0, 0.0])
    # from zero, a rising input needs a > τ_min: 0.95 stays 0 on the way up
    np.testing.assert_allclose(quantize([0.95, 1.0, 1.05], d, tm), [0.0, 0.0, 1.0])


def test_reversal_inside_band_holds():
    """Up a little, down a little, inside one band: the output never changes."""
    d, tm = 0.05, 0.01
    x = 0.5 + 0.001 * np.sin(np.linspace(0, 20, 400))
    q = quantize(x, d, tm)
    assert transmissions(q) == 1  # the first jump from 0, then held


def test_multilevel_jump_equals_slow_ramp():
    d, tm = 0.01, 0.005
    for a in (0.0051, 0.37, 12.0, 4.5e3):
        jump = quantize([a], d, tm)[-1]
        ramp = quantize(np.linspace(0, a, 5000), d, tm)[-1]
        assert jump == ramp
        fall = quantize([10 * a, a], d, tm)[-1]
        slow = quantize(np.linspace(10 * a, a, 5000), d, tm)[-1]
        assert fall == slow


def test_sign_change_passes_through_zero():
    d, tm = 0.1, 1.0
    pos = quantize([5.0], d, tm)[0]
    q = quantize([5.0, -5.0, 5.0], d, tm)
    assert q[0] == pos and q[1] == -pos and q[2] == pos
    assert quantize([5.0, 0.0], d, tm)[-1] == 0.0


def test_static_log_quantizer():
    lq = LogQuantizer(delta=0.1, tau_min=0.5)
    x = np.linspace(-30, 30, 20001)
    q = lq.run(x)
    nz = q != 0
    assert np.all(np.abs(q[nz] - x[nz]) <= 0.1 * np.abs(x[nz]) * (1 + 1e-12))
    assert np.all(np.abs(x[~nz]) <= 0.5 / 1.1 + 1e-15)
    # memoryless: the same input gives the same output whatever came before
    assert lq.run([3.0])[0] == lq.run([20.0, 3.0])[1]


def test_no_quantizer_is_identity():
    x = np.random.default_rng(1).normal(size=100)
    np.testing.assert_array_equal(NoQuantizer().run(x), x)


def test_transmissions_counts_changes():
    assert transmissions([0, 0, 1, 1, 2, 2, 0]) == 3
    assert transmissions([1, 1]) == 1  # the first sample differs from the zero state


@pytest.mark.parametrize("kw, field", [
    (dict(delta=1.0, tau_min=0.1), "quantizer.delta"),
    (dict(delta=0.0, tau_min=0.1), "quantizer.delta"),
    (dict(delta=0.1, tau_min=0.0), "quantizer.tau_min"),
])
def test_bad_parameters(kw, field):
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
        quantize([1.0], **kw)


def test_nonfinite_samples_rejected():
    with pytest.raises(ValueError, match="finite"):
        quantize([1.0, float("nan")], 0.1, 0.1)


@settings(max_examples=200, deadline=None)
@given(deltas, tau_mins, st.integers(1, 400), st.floats(-6.0, 6.0))
def test_the_search_from_the_level_held_finds_the_level_the_logarithms_find(delta, tau_min, k,
                                                                             jump):
    """``max{j : up_j < a}`` searched from the level held ``k`` (an input near its band) and
    from the logarithms' estimate: the same level, for inputs from a few levels below to a few
    above (``jump`` in levels of ratio (1+δ)/(1−δ)), and for the neighbours of each threshold."""
    from usvtrack.control.quantizer import _rising_target, _tau_i, _up_of

    rho = (1.0 + delta) / (1.0 - delta)
    up = _up_of(k, _tau_i((k + 1) // 2, delta, tau_min), delta)
    none = (-1, 0.0, -1, 0.0)
    for a in (up * rho ** jump, up, math.nextafter(up, 0.0), math.nextafter(up, math.inf)):
        if a > 0.0 and math.isfinite(a):
            assert _rising_target(a, delta, tau_min, none, k)[0] == \
                _rising_target(a, delta, tau_min, none, 0)[0]
