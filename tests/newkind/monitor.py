"""models/monitor.py of a copy of the package that adds a kind (tests/test_new_kind.py): the
built-ins of the ``monitor`` kind, registering themselves."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.component import REGISTRIES, Monitor
from ..core.jit import kernel
from ..core.params import Params, param


@dataclass(frozen=True)
class NoMonitorParams(Params):
    """No parameters."""

    section = "monitor"

    def to_array(self) -> np.ndarray:
        return np.zeros(0)


@kernel
def nothing(t, eta_nu, p):
    return ()


class NoMonitor(Monitor):
    name = "none"
    description = "watches nothing"
    source = "-"
    params_class = NoMonitorParams
    kernels = {"step": nothing}


@dataclass(frozen=True)
class SpeedParams(Params):
    """A speed to compare with."""

    section = "monitor"
    U_ref: float = param(0.5, lo=0.0, unit="m/s", doc="speed to compare with")

    def to_array(self) -> np.ndarray:
        return np.array([self.U_ref])


@kernel
def speed_step(t, eta_nu, p):
    U = math.sqrt(eta_nu[3] * eta_nu[3] + eta_nu[4] * eta_nu[4])
    return U, U - p[0]


class Speed(Monitor):
    name = "speed"
    description = "speed over water and its excess over U_ref"
    source = "tests/newkind"
    params_class = SpeedParams
    signal_names = ("speed", "speed_excess")
    kernels = {"step": speed_step}


REGISTRIES["monitor"].add(NoMonitor)
REGISTRIES["monitor"].add(Speed)
