"""The open-loop controller: constant commands, for model checks and manoeuvres."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.component import Controller
from ..core.jit import kernel
from ..core.params import Params, param
from ..core.status import D_NONE, OK

__all__ = ["OpenLoopParams", "OpenLoop"]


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
