"""The vessel models and thrusters as CasADi expressions, from the simulator's own equations.

A vessel's compiled ``rhs`` is a Python function that numba compiles; :func:`symbolic_twin`
runs **the same function** on CasADi symbols. Its code object is reused as it is; only the
names it looks up change: the kernels it calls go to their symbolic twins in turn, the
leaves of :mod:`usvtrack.core.vmath` and the ``math`` module to CasADi's functions, and the
builtins ``abs``, ``min``, ``max`` to ``fabs``, ``fmin``, ``fmax``. The physics is written
once; there is no second hand-written copy to drift from the first. A kernel that branches on
a value (``if T >= 0``) cannot run on a symbol: CasADi refuses to turn it into a bool, and
:func:`vessel_function` reports the component as not differentiable, by name.

The thrusters' ``step`` branches (the sign of a propeller's thrust, its speed limit), so a
thruster instead declares its settled allocation as matrices
(:class:`usvtrack.models.thrusters.Allocation`): the applied forces ``G c`` and the
actuators' thrusts ``A c`` of a command ``c`` with their limits. ``tests/test_symbolic.py``
checks both against the compiled kernels on random states and inputs, to 1e-9.

CasADi (``pip install usvtrack[optimal]``) is imported when a function here is first called.
"""

from __future__ import annotations

import functools
import math
import types
from typing import Any

import numpy as np

from ..core import vmath
from ..core.jit import _ALL, _STANDINS, _rebound
from ..core.params import ConfigError

__all__ = ["casadi", "symbolic_twin", "vessel_function", "allocation_of", "NotDifferentiable",
           "differentiable_vessels", "differentiable_thrusters"]


class NotDifferentiable(ConfigError):
    """A component that the optimiser cannot differentiate (one line, naming it)."""


def casadi():
    """The ``casadi`` module, or a one-line error saying how to install it."""
    try:
        import casadi as ca
    except ImportError:
        raise ConfigError("casadi", "not installed", "the optimal-control tools need CasADi: "
                          "pip install 'usvtrack[optimal]' (or pip install casadi)") from None
    return ca


@functools.cache
def _namespaces() -> tuple[dict[int, Any], types.ModuleType]:
    """What a kernel's names become on symbols (made once): the vmath leaves by identity, and
    one module of CasADi's functions that stands for both ``vmath`` and ``math``."""
    ca = casadi()
    fns = {"sqrt": ca.sqrt, "exp": ca.exp, "log": ca.log, "sin": ca.sin, "cos": ca.cos,
           "tan": ca.tan, "atan2": ca.atan2, "hypot": lambda x, y: ca.sqrt(x * x + y * y),
           "cos_sin": lambda x: (ca.cos(x), ca.sin(x)), "fabs": ca.fabs, "tanh": ca.tanh,
           "atan": ca.atan, "pi": math.pi, "inf": math.inf}
    leaves = {id(getattr(vmath, n)): f for n, f in fns.items()
              if callable(f) and hasattr(vmath, n)}
    ns = types.ModuleType("vmath and math (symbolic)")
    for n, f in fns.items():
        setattr(ns, n, f)
    return leaves, ns


_SYM: dict[int, Any] = {}


class _View(types.ModuleType):
    """A package module as a symbolic kernel sees it: each attribute through ``swap``."""

    def __init__(self, module: types.ModuleType, swap) -> None:
        super().__init__(module.__name__)
        self._module, self._swap = module, swap

    def __getattr__(self, name: str) -> Any:
        return self._swap(getattr(self._module, name))


def symbolic_twin(d):
    """The kernel ``d`` as a function of CasADi symbols: its own Python function (same code
    object) with its kernels, vmath leaves, ``math`` and ``abs``/``min``/``max`` swapped for
    symbolic ones (module docstring). ``d`` itself if it is not a kernel."""
    ca = casadi()
    leaves, ns = _namespaces()
    if id(d) in leaves:
        return leaves[id(d)]
    if id(d) not in _ALL or id(d) in _STANDINS:
        return d
    twin = _SYM.get(id(d))
    if twin is None:
        def swap(v):
            if id(v) in leaves:
                return leaves[id(v)]
            if id(v) in _ALL:
                return symbolic_twin(v)
            if v is vmath or v is math:
                return ns
            if isinstance(v, types.ModuleType) and v.__name__.startswith("usvtrack."):
                return _View(v, swap)  # a kernel called through its module's attribute
            return v

        twin, fill = _rebound(d.py_func, swap)
        _SYM[id(d)] = twin
        fill()
        twin.__globals__.update(abs=ca.fabs, min=ca.fmin, max=ca.fmax)
    return twin


def vessel_function(vessel: type, params: Any):
    """``f(x, tau, current) -> x_dot``: the vessel's ``rhs`` kernel (:func:`symbolic_twin`) as
    a CasADi Function of the state ``(x, y, ψ, u, v, r)``, the total forces ``(X, Y, N)`` and
    the earth-frame current ``(V_cx, V_cy)``; ``c, s`` are ``cos ψ, sin ψ``. A
    :class:`NotDifferentiable` error names a vessel that does not declare ``differentiable``
    or whose ``rhs`` does not run on symbols."""
    ca = casadi()
    if not getattr(vessel, "differentiable", False):
        raise NotDifferentiable("vessel.model", vessel.name, "is not differentiable (it does "
                                "not declare differentiable = True): the optimiser needs a "
                                f"model it can differentiate; differentiable: "
                                f"{', '.join(differentiable_vessels())}")
    x, tau, cur = ca.SX.sym("x", 6), ca.SX.sym("tau", 3), ca.SX.sym("current", 2)
    kp = vessel.kernel_params(params, None)
    try:
        out = symbolic_twin(vessel.kernel("rhs"))(
            ca.cos(x[2]), ca.sin(x[2]), (x[3], x[4], x[5]), (tau[0], tau[1], tau[2]),
            (cur[0], cur[1]), kp)
    except Exception as exc:  # a branch on a symbol, an unsupported function
        raise NotDifferentiable("vessel.model", vessel.name, "is not differentiable: its rhs "
                                f"does not run on CasADi symbols ({type(exc).__name__}: "
                                f"{str(exc).splitlines()[0] if str(exc) else ''})") from None
    return ca.Function(f"{vessel.name}_rhs", [x, tau, cur], [ca.vertcat(*out)],
                       ["x", "tau", "current"], ["x_dot"])


def allocation_of(thruster: type, params: Any):
    """The thruster's :class:`~usvtrack.models.thrusters.Allocation` as arrays ``(G, A, lo,
    hi, names)``; :class:`NotDifferentiable` if it declares none."""
    alloc = getattr(thruster, "allocation", None)
    if alloc is None:
        raise NotDifferentiable("thruster.kind", thruster.name, "is not differentiable (it "
                                "declares no allocation): differentiable: "
                                f"{', '.join(differentiable_thrusters())}")
    a = alloc(params)
    G = np.array(a.G, dtype=float).reshape(3, 2)
    A = np.array(a.A, dtype=float).reshape(-1, 2)
    return G, A, np.array(a.lo, dtype=float), np.array(a.hi, dtype=float), tuple(a.names)


def differentiable_vessels() -> list[str]:
    """Names of the registered vessels that declare themselves differentiable."""
    from . import VESSELS

    return [n for n, c in VESSELS.items() if getattr(c, "differentiable", False)]


def differentiable_thrusters() -> list[str]:
    """Names of the registered thrusters that declare an allocation."""
    from . import THRUSTERS

    return [n for n, c in THRUSTERS.items() if getattr(c, "allocation", None) is not None]
