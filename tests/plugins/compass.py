"""A plug-in sensor written as a user would (docs/components.md): a magnetic compass with a
constant deviation, heading only; used in a chain by tests/test_sensor_chain.py."""
from dataclasses import dataclass

import numpy as np

import usvtrack


@dataclass(frozen=True)
class CompassParams(usvtrack.Params):
    section = "sensor"
    deviation: float = usvtrack.param(0.01, lo=-1.0, hi=1.0, unit="rad", doc="constant deviation")

    def to_array(self):
        return np.array([self.deviation])


@usvtrack.kernel
def compass_step(k, eta_nu, state, p):
    eta_m = (eta_nu[0], eta_nu[1], eta_nu[2] + p[0], eta_nu[3], eta_nu[4], eta_nu[5])
    return eta_m, (eta_m[2],), state


class Compass(usvtrack.Sensor):
    name = "compass"
    description = "heading with a constant deviation"
    source = "-"
    params_class = CompassParams
    signal_names = ("compass_psi",)
    kernels = {"init": usvtrack.no_state, "step": compass_step}
