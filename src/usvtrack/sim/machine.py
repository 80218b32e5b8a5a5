"""A scenario's controller as a Python state machine over explicit state tuples.

The same compiled kernels as the loop: ``init`` and ``step`` of the controller component, the
reference's output and the position error and bound of (10), (15). Useful to drive a law from
outside (a test, a co-simulation, a learning environment) and to check the loop against it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..control.funnel import performance_bound
from ..core.status import Status
from ..models.reference import position_error
from .simulate import kernel_args

__all__ = ["ControllerMachine"]


class ControllerMachine:
    """``init(t, xs) -> state``; ``step(t, Ts, xs, state) -> ((τ_u, τ_r), next, signals,
    status)``, with ``xs`` the 9 integrated values ``(x, y, ψ, u, v, r, η_d)``.

    Parameters
    ----------
    scenario : Scenario
        Provides the controller, its nominal model, the reference and the bound.
    """

    def __init__(self, scenario: Any) -> None:
        self.scenario = scenario
        self.component = scenario.component("controller")
        self._reference = scenario.component("reference").kernels["output"]
        a = kernel_args(scenario)
        self._pc, self._pm, self._pr, self._pf = a.pc, a.pm, a.pr, a.pf

    def _measure(self, t: float, xs) -> tuple:
        xs = tuple(float(v) for v in xs)
        ref = self._reference(t, xs[6:9], self._pr)
        x_e, y_e, R_e = position_error(xs[0], xs[1], ref[0], ref[1])
        b1, b1_dot = performance_bound(t, self._pf)
        return xs[:6], ref, (x_e, y_e, R_e, b1, b1_dot)

    def init(self, t: float, xs) -> np.ndarray:
        """Controller state at time ``t``."""
        eta_nu, ref, track = self._measure(float(t), xs)
        _status, _detail, cs = self.component.kernels["init"](float(t), eta_nu, ref, track,
                                                              self._pm, self._pc)
        return np.array(cs, dtype=float)

    def step(self, t: float, Ts: float, xs, cs):
        """One sample: returns ``((τ_u, τ_r), next_state, signals, status)``; ``signals`` maps
        the controller's signal names to values, ``status`` is ``"ok"``, ``"pp_violated"`` …"""
        eta_nu, ref, track = self._measure(float(t), xs)
        status, _detail, tau_u, tau_r, sig, nxt = self.component.kernels["step"](
            float(t), float(Ts), eta_nu, ref, track, tuple(float(v) for v in cs), self._pm,
            self._pc)
        return ((tau_u, tau_r), np.array(nxt, dtype=float),
                dict(zip(self.component.signal_names, sig, strict=True)),
                Status(status).label)
