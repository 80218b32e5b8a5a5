"""The open-loop controller: constant commands, for model checks and manoeuvres."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.component import Controller
from ..core.jit import kernel
from ..core.params import Params, param
from ..core.status import D_NONE, OK

__all__ = ["OpenLoopParams", "OpenLoop", "ZigZagParams", "ZigZag"]


@dataclass(frozen=True)
class OpenLoopParams(Params):
    """The constant surge force and yaw moment sent at every sample."""

    section = "controller"
    tau_u: float = param(0.0, doc="constant surge force tau_u")
    tau_r: float = param(0.0, doc="constant yaw moment tau_r")

    def to_array(self) -> np.ndarray:
        return np.array([self.tau_u, self.tau_r], dtype=np.float64)


@kernel
def open_loop_init(t, eta_nu, ref, track, pm, pk):
    """No state."""
    return OK, D_NONE, ()


@kernel
def open_loop_step(t, Ts, eta_nu, ref, track, state, pm, pk):
    """``(τ_u, τ_r)`` = the configured constants, whatever the state."""
    return OK, D_NONE, pk[0], pk[1], (), state


class OpenLoop(Controller):
    """Constant commands; the run is not ended by the prescribed bound."""

    name = "open-loop"
    description = "constant tau_u, tau_r (model checks, turning circles); ignores the bound"
    source = "-"
    params_class = OpenLoopParams
    kernels = {"init": open_loop_init, "step": open_loop_step}
    bounded = False
    command_equation = "the constant commands"


@dataclass(frozen=True)
class ZigZagParams(Params):
    """A zig-zag manoeuvre: constant thrust, a yaw moment whose sign flips each time the
    heading passes ``±angle`` from ``psi0`` (the τ-actuated form of the rudder zig-zag test)."""

    section = "controller"
    tau_u: float = param(0.0, doc="constant surge force tau_u")
    tau_r: float = param(0.0, lo=0.0, doc="magnitude of the yaw moment")
    angle: float = param(0.17453292519943295, lo=0.0, hi=3.14, lo_open=True, unit="rad",
                         doc="heading change that flips the moment (10 deg)")
    psi0: float = param(0.0, unit="rad", doc="the heading the angle is counted from")

    def to_array(self) -> np.ndarray:
        return np.array([self.tau_u, self.tau_r, self.angle, self.psi0], dtype=np.float64)


@kernel
def zigzag_init(t, eta_nu, ref, track, pm, pk):
    """Start turning to starboard (positive moment)."""
    return OK, D_NONE, (1.0,)


@kernel
def zigzag_step(t, Ts, eta_nu, ref, track, state, pm, pk):
    """Flip the moment's sign once the heading has passed the angle on its side."""
    sign = state[0]
    dpsi = eta_nu[2] - pk[3]
    if sign > 0.0 and dpsi >= pk[2]:
        sign = -1.0
    elif sign < 0.0 and dpsi <= -pk[2]:
        sign = 1.0
    return OK, D_NONE, pk[0], sign * pk[1], (dpsi,), (sign,)


class ZigZag(Controller):
    """The zig-zag manoeuvre's switching yaw moment; not ended by the bound."""

    name = "zigzag"
    description = "zig-zag test: constant thrust, yaw moment flipped at +-angle of heading change"
    source = "ITTC manoeuvring test procedures (7.5-04-02-01), tau-actuated form"
    params_class = ZigZagParams
    state_names = ("zigzag_sign",)
    signal_names = ("heading_change",)
    kernels = {"init": zigzag_init, "step": zigzag_step}
    bounded = False
    command_equation = "tau_r = +-tau_r, flipped at +-angle"
