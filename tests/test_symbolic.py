"""The models the optimiser differentiates are the simulator's models (docs/feasibility.md).

Every registered vessel that declares itself differentiable: its ``rhs`` run on CasADi symbols
(the same Python function the compiler compiles) equals the compiled ``rhs`` to 1e-9 on random
states, forces and currents. Every thruster that declares an allocation: the allocation's
forces equal the compiled ``step`` of settled shafts, and its limits say exactly when the
compiled step clips. A component that cannot be differentiated is refused by name.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

pytest.importorskip("casadi")

from usvtrack import kernel  # noqa: E402
from usvtrack.core.params import ConfigError  # noqa: E402
from usvtrack.models import THRUSTERS, VESSELS  # noqa: E402
from usvtrack.models.paper_vessel import PaperVessel, paper_rhs  # noqa: E402
from usvtrack.models.symbolic import (  # noqa: E402
    NotDifferentiable,
    allocation_of,
    differentiable_thrusters,
    differentiable_vessels,
    vessel_function,
)
from usvtrack.models.thrusters import IdealThruster  # noqa: E402


def test_every_built_in_vessel_and_thruster_is_differentiable():
    assert {"paper", "supply", "cybership2", "otter"} <= set(differentiable_vessels())
    assert {"ideal", "thrust-lag", "otter", "cybership2"} <= set(differentiable_thrusters())


@pytest.mark.parametrize("name", differentiable_vessels())
def test_the_symbolic_rhs_equals_the_compiled_rhs(name):
    V = VESSELS.get(name)
    p = V.example()
    f = vessel_function(V, p)
    M = np.diag(V.mass_matrix(p))
    L = float(V.length)
    rng = np.random.default_rng(2026)
    worst = 0.0
    for _ in range(300):
        x = rng.normal(size=6) * [20 * L, 20 * L, 3.0, 1.0, 0.5, 1.0 / L]
        tau = rng.normal(size=3) * M * [1.0, 0.3, 1.0 / L]
        cur = rng.normal(size=2) * 0.3
        sym = np.asarray(f(x, tau, cur)).ravel()
        compiled = V.rhs(0.0, x, tau, p, cur)
        worst = max(worst, float(np.max(np.abs(sym - compiled) / (1.0 + np.abs(compiled)))))
    assert worst <= 1e-9


_THRUSTERS = [("ideal", {}), ("thrust-lag", {"tau_u_max": 2.0, "tau_r_max": 0.5}),
              ("otter", {}), ("cybership2", {}), ("cybership2", {"bow_thruster": "on"}),
              ("cybership2", {"u_ref": 0.1, "T_n": 0.2})]


@pytest.mark.parametrize(("name", "changes"), _THRUSTERS)
def test_the_allocation_is_the_compiled_step_of_settled_shafts(name, changes):
    T = THRUSTERS.get(name)
    p = T.params_class(**changes)
    kp = T.kernel_params(p, SimpleNamespace(simulation=SimpleNamespace(Ts=0.01)))
    step, init = T.kernel("step"), T.kernel("init")
    G, A, lo, hi, names = allocation_of(T, p)
    assert len(names) == len(A) == len(lo) == len(hi)
    limits = T.force_limits(p) or (3.0, 1.0)
    rng = np.random.default_rng(7)
    inside = outside = 0
    for _ in range(60):
        c = rng.uniform(-1.3, 1.3, size=2) * np.array(limits)
        state = init(kp)
        for _ in range(4000):  # the lags settle (a = exp(-Ts/T) <= 0.98)
            out = step(0.01, c[0], c[1], state, kp)
            state = out[6]
        X, Y, N, sat_u, sat_r = out[:5]
        thrust = A @ c
        if np.all(thrust < hi - 1e-6) and np.all(thrust > lo + 1e-6):
            inside += 1
            np.testing.assert_allclose([X, Y, N], G @ c, rtol=1e-9, atol=1e-12)
            assert not (sat_u or sat_r)
        elif np.any(thrust > hi + 1e-6) or np.any(thrust < lo - 1e-6):
            outside += 1
            assert sat_u or sat_r
    assert inside > 5
    assert outside > 5 or not len(A)


@kernel
def _branchy_rhs(c, s, nu, tau, current, p):
    out = paper_rhs(c, s, nu, tau, current, p)
    if nu[0] > 0.0:  # a branch on the state: no symbol can take it
        return out
    return out


class _Branchy(PaperVessel):
    name = "branchy"
    kernels = {"rhs": _branchy_rhs}


class _Undeclared(PaperVessel):
    name = "undeclared"
    differentiable = False


class _NoAllocation(IdealThruster):
    name = "no-allocation"
    allocation = None


def test_components_that_cannot_be_differentiated_are_refused_by_name():
    with pytest.raises(NotDifferentiable, match=r"vessel.model = 'branchy': is not "
                       r"differentiable: its rhs does not run on CasADi symbols"):
        vessel_function(_Branchy, _Branchy.example())
    with pytest.raises(NotDifferentiable, match=r"vessel.model = 'undeclared': .*declare "
                       r"differentiable = True"):
        vessel_function(_Undeclared, _Undeclared.example())
    with pytest.raises(NotDifferentiable, match=r"thruster.kind = 'no-allocation': .*declares "
                       r"no allocation"):
        allocation_of(_NoAllocation, _NoAllocation.example())
    assert issubclass(NotDifferentiable, ConfigError)  # one line, exit 2 on the command line
