"""Navigation grades: the noise ladder of docs/sensors.md, one source for the stress families,
``usvtrack montecarlo --sensor`` and ``benchmarks/noise.py``.

Each grade is a ``gnss`` sensor (:mod:`usvtrack.models.sensor`) in physical units: a receiver's
fix rate, latency, white noise and bias, a heading sensor, and the motion sensors' velocity
noise. Sources and what is assumed: docs/sensors.md, "The noise ladder".

The paper's vessel (and ``supply``) is Fossen's non-dimensional "bis" model of a 76.2 m supply
vessel (docs/models.md): its unit of length is ``L = 76.2 m``, of time ``√(L/g) = 2.787 s``, of
speed ``√(g L) = 27.34 m/s``. :func:`grade_settings` gives it the same physical grade in those
units: distances divided by L, speeds by √(gL), times by √(L/g), rates (fixes per second, yaw
rate) multiplied by √(L/g); angles unchanged.
"""

from __future__ import annotations

import math
from typing import Any

from ..core.component import REGISTRIES

__all__ = ["GRADES", "grade_settings", "kalman_settings"]

#: the grades in physical units (m, s, rad)
GRADES: dict[str, dict[str, float]] = {
    "rtk": dict(rate=10.0, latency=0.05, sigma_pos=0.01, bias_pos=0.005, bias_T=300.0,
                sigma_psi=0.002, bias_psi=0.0, sigma_u=0.01, sigma_v=0.01, sigma_r=0.002),
    "dgnss": dict(rate=5.0, latency=0.1, sigma_pos=0.5, bias_pos=0.5, bias_T=600.0,
                  sigma_psi=0.01, bias_psi=0.005, sigma_u=0.02, sigma_v=0.02, sigma_r=0.005),
    "sbas": dict(rate=1.0, latency=0.2, sigma_pos=1.5, bias_pos=1.5, bias_T=900.0,
                 sigma_psi=0.017, bias_psi=0.01, sigma_u=0.05, sigma_v=0.05, sigma_r=0.01),
}
_G = 9.81
_LENGTH = ("sigma_pos", "bias_pos")
_SPEED = ("sigma_u", "sigma_v")
_TIME = ("latency", "bias_T")
_RATE = ("rate", "sigma_r")


def grade_settings(grade: str, vessel: str, seed: int | None = None) -> list[tuple[str, Any]]:
    """The dotted-path settings of navigation grade ``grade`` for a scenario of vessel model
    ``vessel`` (scaled to the bis units for a model that declares ``bis_length``); ``ideal``
    is the ideal sensor. ``seed``: the sensor's seed, if given."""
    if grade == "ideal":
        return [("sensor.kind", "ideal")]
    out: list[tuple[str, Any]] = [("sensor.kind", "gnss")]
    out += [(f"sensor.{k}", v) for k, v in _scaled(grade, vessel).items()]
    return out + ([("sensor.seed", seed)] if seed is not None else [])


def _scaled(grade: str, vessel: str) -> dict[str, float]:
    """Grade ``grade``'s numbers in the units of vessel model ``vessel``."""
    g = dict(GRADES[grade])
    L = REGISTRIES["vessel"].get(vessel, "vessel.model").bis_length
    if L:
        t = math.sqrt(L / _G)
        for k in _LENGTH:
            g[k] /= L
        for k in _SPEED:
            g[k] /= math.sqrt(_G * L)
        for k in _TIME:
            g[k] /= t
        for k in _RATE:
            g[k] *= t
    return g


def kalman_settings(grade: str, vessel: str) -> list[tuple[str, Any]]:
    """The ``kalman`` estimator told grade ``grade``'s sensor (for vessel model ``vessel``,
    scaled as :func:`grade_settings`): its fix and heading deviations, its latency, and the
    random walks of dead reckoning with the motion sensors' noise, ``q = σ_u²`` (m²/s per
    m²/s² of velocity noise over a second) and ``q_psi = σ_r²``."""
    g = _scaled(grade, vessel)
    return [("estimator.kind", "kalman"), ("estimator.sigma_pos", g["sigma_pos"]),
            ("estimator.sigma_psi", g["sigma_psi"]), ("estimator.q_pos", g["sigma_u"] ** 2),
            ("estimator.q_psi", g["sigma_r"] ** 2), ("estimator.latency", g["latency"])]
