"""Slowly varying wave drift forces from a JONSWAP sea, seeded.

The elevation is a sum of ``n`` sinusoids, ``ζ(t) = Σ a_i cos(ω_i t + φ_i)`` with
``a_i = √(2 S(ω_i) Δω)`` over ``ω ∈ [0.5 ω_p, 3 ω_p]`` and phases ``φ_i`` drawn from the seed
(the standard random-phase realisation, Fossen 2011, §8.2.1). ``S`` is the JONSWAP spectrum
(DNV-RP-C205, §3.5.5):

    S(ω) = A_γ (5/16) H_s² ω_p⁴ ω⁻⁵ exp(−(5/4)(ω/ω_p)⁻⁴) γ^exp(−(ω − ω_p)²/(2 σ² ω_p²)),
    A_γ = 1 − 0.287 ln γ,  σ = 0.07 (ω ≤ ω_p), 0.09 (ω > ω_p),  ω_p = 2π/T_p.

The forces follow Newman's approximation with a constant drift coefficient per axis:
``τ_w,j(t) = K_j ζ(t)²`` — a mean drift ``K_j Σ a_i²/2 ≈ K_j H_s²/16`` plus its slow
(difference-frequency) and fast (sum-frequency) variations. The coefficients ``K`` stand for
the vessel's drift-force coefficients and are the user's to choose; the forces act in the body
axes (the heading's effect on the drift coefficients is not modelled).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core import vmath
from ..core.component import Disturbance
from ..core.jit import kernel
from ..core.kernels import keep_state, no_state
from ..core.params import ConfigError, Params, param

__all__ = ["WavesParams", "Waves", "jonswap"]


def jonswap(omega: np.ndarray, Hs: float, Tp: float, gamma: float) -> np.ndarray:
    """The JONSWAP spectral density S(ω) [m² s] (DNV-RP-C205, §3.5.5)."""
    wp = 2.0 * math.pi / Tp
    w = np.asarray(omega, dtype=float)
    sigma = np.where(w <= wp, 0.07, 0.09)
    A = 1.0 - 0.287 * math.log(gamma)
    return (A * 5.0 / 16.0 * Hs * Hs * wp ** 4 * w ** -5.0 * np.exp(-1.25 * (w / wp) ** -4.0)
            * gamma ** np.exp(-((w - wp) ** 2) / (2.0 * sigma ** 2 * wp ** 2)))


@dataclass(frozen=True)
class WavesParams(Params):
    """The sea state, the drift coefficients and the seed of the realisation."""

    section = "disturbance"
    Hs: float = param(1.0, lo=0.0, hi=30.0, unit="m", doc="significant wave height")
    Tp: float = param(8.0, lo=0.5, hi=30.0, unit="s", doc="peak period")
    gamma: float = param(3.3, lo=1.0, hi=7.0, doc="JONSWAP peak enhancement (1: Pierson-Moskowitz)")
    K_u: float = param(0.01, doc="surge drift coefficient (force per m^2 of elevation squared)")
    K_v: float = param(0.01, doc="sway drift coefficient")
    K_r: float = param(0.001, doc="yaw drift coefficient")
    n: int = param(30, lo=1, hi=500, kind=int, doc="number of wave components")
    seed: int = param(0, lo=0, kind=int, doc="seed of the phases (part of the scenario)")

    def validate(self) -> None:
        if self.Hs > 0 and not self.Tp > 0:
            raise ConfigError("disturbance.Tp", self.Tp, "must be > 0")

    def components(self) -> np.ndarray:
        """``(n, 3)``: amplitude, frequency and phase of every component."""
        wp = 2.0 * math.pi / self.Tp
        edges = np.linspace(0.5 * wp, 3.0 * wp, self.n + 1)
        w = 0.5 * (edges[1:] + edges[:-1])
        a = np.sqrt(2.0 * jonswap(w, self.Hs, self.Tp, self.gamma) * np.diff(edges))
        phase = np.random.default_rng(np.random.SeedSequence(self.seed)).uniform(
            0.0, 2.0 * math.pi, self.n)
        return np.stack([a, w, phase], axis=1)

    def to_array(self) -> np.ndarray:
        return np.concatenate([[self.K_u, self.K_v, self.K_r], self.components().ravel()])


@kernel
def _forces(t, p):
    n, arr = p
    zeta = 0.0
    for i in range(n):
        j = 3 + 3 * i
        zeta += arr[j] * vmath.cos(arr[j + 1] * t + arr[j + 2])
    z2 = zeta * zeta
    return arr[0] * z2, arr[1] * z2, arr[2] * z2


@kernel
def waves_stages(t, h, state, p):
    """The drift forces at the three RK4 stage times."""
    return _forces(t, p), _forces(t + 0.5 * h, p), _forces(t + h, p)


class Waves(Disturbance):
    """Newman-approximated drift forces of a seeded JONSWAP sea."""

    name = "waves"
    description = "slowly varying drift forces of a seeded JONSWAP sea (Newman's approximation)"
    source = "Fossen 2011, sec. 8.2; DNV-RP-C205 sec. 3.5.5 (JONSWAP)"
    params_class = WavesParams
    kernels = {"init": no_state, "update": keep_state, "stages": waves_stages}

    @classmethod
    def kernel_params(cls, params: WavesParams, scenario) -> tuple:
        """``(n, array)``: the array's length varies with n, the compiled signature does not."""
        return (params.n, params.to_array())
