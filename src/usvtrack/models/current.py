"""An ocean current: irrotational, uniform, constant or slowly turning in the earth frame.

``V_c(t) = V (cos β(t), sin β(t))`` with ``β(t) = β0 + β̇ t`` the direction the current flows
towards. It exerts no force of its own: it enters the vessel models through the relative
velocity ``ν_r = ν − R(ψ)ᵀ V_c`` in C and D (Fossen 2011, §10.3; the property used there holds
for a current constant in the earth frame, so a turning current is treated as constant over
each RK4 stage — keep β̇ small).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core import vmath
from ..core.component import Disturbance
from ..core.jit import kernel
from ..core.kernels import keep_state, no_state
from ..core.params import Params, param

__all__ = ["CurrentParams", "Current"]


@dataclass(frozen=True)
class CurrentParams(Params):
    """Speed and direction of the current."""

    section = "disturbance"
    V: float = param(0.1, lo=0.0, hi=10.0, unit="m/s", doc="current speed")
    beta: float = param(0.0, lo=-2 * math.pi, hi=2 * math.pi, unit="rad",
                        doc="direction the current flows towards, from the x axis")
    beta_rate: float = param(0.0, lo=-0.1, hi=0.1, unit="rad/s",
                             doc="turning rate of the direction (slowly turning current)")

    def to_array(self) -> np.ndarray:
        return np.array([self.V, self.beta, self.beta_rate], dtype=np.float64)


@kernel
def _at(t, p):
    b = p[1] + p[2] * t
    return 0.0, 0.0, 0.0, p[0] * vmath.cos(b), p[0] * vmath.sin(b)


@kernel
def current_stages(t, h, state, p):
    """No forces; the current at the three RK4 stage times."""
    return _at(t, p), _at(t + 0.5 * h, p), _at(t + h, p)


class Current(Disturbance):
    """A uniform current through the relative velocity."""

    name = "current"
    description = "uniform irrotational current (constant or slowly turning), via nu_r"
    source = "Fossen 2011, Handbook of Marine Craft Hydrodynamics, sec. 10.3"
    params_class = CurrentParams
    signal_names = ("tau_wu", "tau_wv", "tau_wr", "V_cx", "V_cy")
    kernels = {"init": no_state, "update": keep_state, "stages": current_stages}
