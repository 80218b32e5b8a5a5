"""Models: vessel invariants, RK4 convergence order, target closed form, errors, RBF norm."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import usvtrack
from usvtrack.control.rbf import RBFParams, _is_lattice, feature_norm, rbf_norm
from usvtrack.models import paper_vessel as vessel
from usvtrack.models.disturbance import DisturbanceParams, sinusoid_stages
from usvtrack.models.target import (
    TargetParams,
    VirtualTarget,
    target_state,
    tracking_errors,
    wrap_angle,
)
from usvtrack.sim.compose import loop_module

rk4_step = loop_module(usvtrack.paper_scenario("I")).rk4_step

VP = vessel.VesselParams()
vel = st.floats(-3.0, 3.0)


@settings(max_examples=200, deadline=None)
@given(vel, vel, vel, st.floats(-math.pi, math.pi))
def test_energy_rate_is_minus_damping_power(u, v, r, psi):
    """With no input, dE/dt = m11 u u̇ + m22 v v̇ + m33 r ṙ = −Σ damping·velocity² exactly:
    the Coriolis terms of (2) do no work."""
    d = vessel.rhs(0.0, [0, 0, psi, u, v, r], [0, 0, 0], VP)
    dE = VP.m11 * u * d[3] + VP.m22 * v * d[4] + VP.m33 * r * d[5]
    P = vessel.damping_power(np.array([u, v, r]), VP)
    assert dE <= 1e-15
    assert math.isclose(dE, -P, rel_tol=1e-9, abs_tol=1e-14)


def _integrate(xs, h, n, Qu=0.0, Qr=0.0, k_d=0.0, target=None):
    pv = VP.kernel_params()
    pt = (target or TargetParams()).kernel_params()
    pd = DisturbanceParams(k_d=k_d).kernel_params()
    xs = tuple(float(x) for x in xs)
    out = [xs]
    for k in range(n):
        w = sinusoid_stages(k * h, h, (), pd)
        xs = rk4_step(k * h, h, xs, (Qu, 0.0, Qr), w, pv, pt)
        out.append(xs)
    return np.array(out)


@settings(max_examples=25, deadline=None)
@given(vel, vel, st.floats(-1.0, 1.0))
def test_zero_input_energy_never_increases(u, v, r):
    """Zero input, no disturbance: the sampled kinetic energy is non-increasing under RK4."""
    traj = _integrate([0, 0, 0.3, u, v, r, 0, 0, 0], 0.01, 2000)
    E = vessel.kinetic_energy(traj[:, 3:6], VP)
    assert np.all(np.diff(E) <= 1e-14 * max(E[0], 1e-300))
    assert E[-1] < E[0] or E[0] == 0.0


def test_rk4_fourth_order_on_target_circle():
    """The target's circle (9) has a closed form; RK4's global error must fall as h⁴."""
    tp = TargetParams(U_d=1.0, V_d=0.3, R_d=0.5)
    T = 20.0
    exact = target_state(T, tp)
    errs = []
    for h in (0.4, 0.2, 0.1, 0.05):
        traj = _integrate([0, 0, 0, 0, 0, 0, *VirtualTarget.initial(tp)], h, int(round(T / h)),
                          target=tp)
        errs.append(np.abs(traj[-1, 6:9] - exact).max())
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(orders - 4.0) < 0.2), orders


def test_rk4_fourth_order_on_vessel():
    """Self-convergence of the vessel with a constant held force: order 4."""
    x0 = [0, 0, 0.2, 0.3, -0.1, 0.05, 0, 0, 0]
    T = 8.0
    ref = _integrate(x0, 0.0125, int(T / 0.0125), Qu=0.05, Qr=0.01, k_d=0.02)[-1]
    errs = []
    for h in (0.4, 0.2, 0.1):
        end = _integrate(x0, h, int(round(T / h)), Qu=0.05, Qr=0.01, k_d=0.02)[-1]
        errs.append(np.abs(end[:6] - ref[:6]).max())
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(orders - 4.0) < 0.35), orders


def test_kinematics():
    d = vessel.rhs(0.0, [1, 2, 0.0, 0.7, 0.2, 0.1], [0, 0, 0], VP)
    assert d[0] == 0.7 and d[1] == 0.2 and d[2] == 0.1


def test_wrap_angle_range():
    for a in np.linspace(-20, 20, 4001):
        w = wrap_angle(a)
        assert -math.pi < w <= math.pi
        assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-12)
    assert wrap_angle(-math.pi) == math.pi


def test_psi_r_dot_matches_numerical_derivative():
    """ψ̇_r from (14)/(42) equals the time derivative of the unwrapped azimuth."""
    tp = TargetParams()
    h = 1e-3
    traj = _integrate([-5, -5, 0.45, 0.4, 0.1, 0.02, *VirtualTarget.initial(tp)], h, 3000, Qu=0.05)
    from usvtrack.models.target import target_rhs

    psi_r, rate = [], []
    for s in traj:
        xd, yd, Rd = target_rhs(0.0, math.cos(s[8]), math.sin(s[8]), s[6:9], tp.kernel_params())
        e = tracking_errors(s[0], s[1], s[2], s[3], s[4], s[6], s[7], s[8], xd, yd, Rd)
        psi_r.append(e[3])
        rate.append(e[5])
    num = np.gradient(np.unwrap(psi_r), h)
    np.testing.assert_allclose(num[5:-5], np.array(rate)[5:-5], rtol=1e-5, atol=1e-7)


def test_azimuth_at_zero_distance_is_target_heading():
    e = tracking_errors(1.0, 2.0, 0.3, 0.5, 0.0, 1.0, 2.0, 0.7, 0.5, 0.0, 0.01)
    assert e[2] == 0.0 and e[3] == 0.7 and e[5] == 0.01  # Remark 3
    assert math.isclose(e[4], 0.4)


def test_error_trig_matches_angles():
    e = tracking_errors(-5.0, -5.0, 0.45, 0.3, 0.1, 0.5, 0.0, 0.05, 0.5, 0.02, 0.01)
    psi_r, psi_e = e[3], e[4]
    np.testing.assert_allclose(e[6:], [math.cos(psi_r), math.sin(psi_r), math.cos(psi_e),
                                       math.sin(psi_e)], rtol=1e-14, atol=1e-15)


@settings(max_examples=100, deadline=None)
@given(vel, vel, vel)
def test_rbf_compiled_equals_reference(u, v, r):
    """Direct sum (7)-(8), its compiled form, and the two-exponential lattice rewrite agree."""
    p = RBFParams()
    ref = float(feature_norm(np.array([u, v, r]), p))
    generic = rbf_norm(u, v, r, p.kernel_params(lattice=False))
    lattice = rbf_norm(u, v, r, p.kernel_params())
    assert p.lattice[0] == 1.0
    # the form is in the layout's length, which the compiled code reads as a constant
    assert len(p.kernel_params()) == 10 + 5 * p.m and _is_lattice(p.kernel_params())
    assert len(p.kernel_params(lattice=False)) == 9 + 5 * p.m
    assert not _is_lattice(p.kernel_params(lattice=False))
    assert math.isclose(generic, ref, rel_tol=1e-13, abs_tol=1e-300)
    assert math.isclose(lattice, ref, rel_tol=1e-12, abs_tol=1e-300)
    assert 0.0 < lattice <= math.sqrt(p.m)


@settings(max_examples=100, deadline=None)
@given(st.floats(-40.0, 40.0), st.floats(-40.0, 40.0), st.floats(-200.0, 200.0),
       st.integers(1, 12), st.floats(0.05, 3.0), st.floats(0.2, 2.0))
def test_rbf_lattice_far_from_centres(u, v, r, m, spacing, width):
    """The lattice form neither overflows nor loses accuracy far outside the centres."""
    centres = tuple(tuple(spacing * (j - m / 2) * x for x in (1.0, -0.5, 0.25))
                    for j in range(m))
    p = RBFParams(centres=centres, widths=(width,) * m)
    ref = float(feature_norm(np.array([u, v, r]), p))
    got = rbf_norm(u, v, r, p.kernel_params())
    assert p.lattice[0] == 1.0
    assert math.isfinite(got)
    assert math.isclose(got, ref, rel_tol=1e-9, abs_tol=1e-150)


def test_rbf_irregular_centres_use_direct_sum():
    p = RBFParams(centres=((0, 0, 0), (1, 0, 0), (3, 0, 0)), widths=(1.0, 1.0, 1.0))
    assert p.lattice[0] == 0.0
    p2 = RBFParams(centres=((0, 0, 0), (1, 0, 0)), widths=(1.0, 2.0))
    assert p2.lattice[0] == 0.0


def test_rbf_paper_preset():
    p = RBFParams()
    assert p.m == 7
    np.testing.assert_array_equal(p.centre_array[:, 0], [-1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5])
    # at a centre the own feature is 1; the others are exp(-3 (0.5 d)² / 2)
    h = feature_norm(np.zeros(3), p)
    expect = math.sqrt(sum(math.exp(-3 * (0.5 * d) ** 2) for d in range(-3, 4)))
    assert math.isclose(float(h), expect, rel_tol=1e-14)
