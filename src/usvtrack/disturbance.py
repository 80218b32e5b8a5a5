"""External disturbance (73): ``τ_w = k_d [sin(ω t), cos(ω t), sin(ω t)]``, ω = 0.01 rad/s."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._jit import kernel
from .params import Params, param

__all__ = ["DisturbanceParams", "disturbance_forces", "forces"]

K_D, OMEGA = range(2)
N_PARAMS = 2


@dataclass(frozen=True)
class DisturbanceParams(Params):
    """Amplitude and frequency of the sinusoidal disturbance (73)."""

    section = "disturbance"
    k_d: float = param(0.01, lo=0.0, doc="disturbance amplitude k_d")
    omega: float = param(0.01, lo=0.0, unit="rad/s", doc="disturbance frequency (0.01 in (73))")

    def to_array(self) -> np.ndarray:
        """The parameters in kernel layout (``K_D, OMEGA``)."""
        return np.array([self.k_d, self.omega], dtype=np.float64)


@kernel
def disturbance_forces(t, p):
    """(73): returns ``(τ_wu, τ_wv, τ_wr)`` at time ``t``."""
    return disturbance_forces_cs(np.cos(p[OMEGA] * t), np.sin(p[OMEGA] * t), p)


@kernel
def disturbance_forces_cs(c, s, p):
    """(73) from ``c = cos ω t``, ``s = sin ω t``."""
    return p[K_D] * s, p[K_D] * c, p[K_D] * s


def forces(t: np.ndarray | float, params: DisturbanceParams) -> np.ndarray:
    """Vectorised (73) for analysis and plots; returns ``[..., 3]``."""
    t = np.asarray(t, dtype=float)
    s = params.k_d * np.sin(params.omega * t)
    return np.stack([s, params.k_d * np.cos(params.omega * t), s], axis=-1)
