"""External disturbances: the paper's sinusoid (73), constant forces and none.

Sinusoid (73): ``τ_w = k_d [sin(ω t), cos(ω t), sin(ω t)]``, ω = 0.01 rad/s in the paper.
Constant: ``τ_w = (τ_wu, τ_wv, τ_wr)`` in the body axes at every instant (a steady push, e.g.
a constant sway force for a drift test).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core import vmath
from ..core.component import Disturbance
from ..core.jit import kernel
from ..core.kernels import keep_state, no_state
from ..core.params import Params, param
from ..core.trig import rotate

__all__ = ["SinusoidParams", "Sinusoid", "NoDisturbanceParams", "NoDisturbance",
           "ConstantForcesParams", "ConstantForces", "DisturbanceParams"]

K_D, OMEGA = range(2)


@dataclass(frozen=True)
class SinusoidParams(Params):
    """Amplitude and frequency of the sinusoidal disturbance (73)."""

    section = "disturbance"
    k_d: float = param(0.01, lo=0.0, doc="disturbance amplitude k_d")
    omega: float = param(0.01, lo=0.0, unit="rad/s", doc="disturbance frequency (0.01 in (73))")

    def to_array(self) -> np.ndarray:
        """The parameters in kernel layout (``K_D, OMEGA``)."""
        return np.array([self.k_d, self.omega], dtype=np.float64)


#: the paper's disturbance parameters (the name of earlier versions)
DisturbanceParams = SinusoidParams


@kernel
def _sinusoid_cs(c, s, p):
    """(73) from ``c = cos ω t``, ``s = sin ω t``."""
    return p[K_D] * s, p[K_D] * c, p[K_D] * s


@kernel
def sinusoid_stages(t, h, state, p):
    """(73) at ``t``, ``t + h/2`` and ``t + h``; the later stages' sines and cosines are those of
    ``ω t`` rotated by ``ω h/2`` and ``ω h`` (:func:`usvtrack.core.trig.rotate`)."""
    om = p[OMEGA]
    ct, st = vmath.cos(om * t), vmath.sin(om * t)
    cm, sm = rotate(ct, st, 0.5 * h * om)
    ce, se = rotate(ct, st, h * om)
    return _sinusoid_cs(ct, st, p), _sinusoid_cs(cm, sm, p), _sinusoid_cs(ce, se, p)


class Sinusoid(Disturbance):
    """The paper's disturbance (73)."""

    name = "sinusoid"
    description = "k_d [sin wt, cos wt, sin wt] in surge, sway and yaw (the paper's (73))"
    source = "Jiang et al. (2021) (73)"
    params_class = SinusoidParams
    kernels = {"init": no_state, "update": keep_state, "stages": sinusoid_stages}


@dataclass(frozen=True)
class NoDisturbanceParams(Params):
    """No disturbance: no parameters."""

    section = "disturbance"

    def to_array(self) -> np.ndarray:
        return np.zeros(0)


@kernel
def zero_stages(t, h, state, p):
    """No forces at any stage."""
    z = (0.0, 0.0, 0.0)
    return z, z, z


class NoDisturbance(Disturbance):
    """Calm water."""

    name = "none"
    description = "no environmental forces"
    source = "-"
    params_class = NoDisturbanceParams
    kernels = {"init": no_state, "update": keep_state, "stages": zero_stages}


@dataclass(frozen=True)
class ConstantForcesParams(Params):
    """Forces and moment held constant in the body axes."""

    section = "disturbance"
    tau_wu: float = param(0.0, unit="N", doc="surge force (body axes)")
    tau_wv: float = param(0.0, unit="N", doc="sway force (body axes)")
    tau_wr: float = param(0.0, unit="N m", doc="yaw moment")

    def to_array(self) -> np.ndarray:
        return np.array([self.tau_wu, self.tau_wv, self.tau_wr])


@kernel
def constant_stages(t, h, state, p):
    """The same forces at every stage."""
    w = (p[0], p[1], p[2])
    return w, w, w


class ConstantForces(Disturbance):
    """Constant body-axis forces: a steady push (a sway force the laws cannot cancel directly,
    a drift test, a bias a law's integral action must take up)."""

    name = "constant"
    description = "forces and a moment held constant in the body axes"
    source = "-"
    params_class = ConstantForcesParams
    kernels = {"init": no_state, "update": keep_state, "stages": constant_stages}
