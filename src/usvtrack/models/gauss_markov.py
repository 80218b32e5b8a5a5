"""First-order Gauss–Markov disturbance forces, seeded and advanced once per control sample.

Per axis ``w_(k+1) = a w_k + σ √(1 − a²) ξ_k`` with ``a = exp(−Ts/T)``, so that each force is a
stationary Gauss–Markov process of time constant ``T`` and standard deviation ``σ`` (Fossen
2011, §8.2, the slowly varying environmental forces). ``ξ_k`` is a standard normal number drawn
from a counter-based generator (SplitMix64 of the seed, the sample index and the axis, then
Box–Muller), so the forces depend only on the seed and the sample: a case gives the same bits
alone, in a batch and on Dask. The forces are held over a sample (all RK4 stages see ``w_k``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core import vmath
from ..core.component import Disturbance
from ..core.jit import kernel
from ..core.params import Params, param

__all__ = ["GaussMarkovParams", "GaussMarkov", "normal", "uniform"]

_NONNEG = dict(lo=0.0)
_POS = dict(lo=0.0, lo_open=True)
_MASK = (1 << 64) - 1


@dataclass(frozen=True)
class GaussMarkovParams(Params):
    """Intensities, time constants and the seed of the three forces (the sample time is the
    scenario's ``simulation.Ts``)."""

    section = "disturbance"
    sigma_u: float = param(0.01, **_NONNEG, doc="standard deviation of the surge force")
    sigma_v: float = param(0.01, **_NONNEG, doc="standard deviation of the sway force")
    sigma_r: float = param(0.005, **_NONNEG, doc="standard deviation of the yaw moment")
    T_u: float = param(20.0, **_POS, unit="s", doc="time constant of the surge force")
    T_v: float = param(20.0, **_POS, unit="s", doc="time constant of the sway force")
    T_r: float = param(20.0, **_POS, unit="s", doc="time constant of the yaw moment")
    seed: int = param(0, lo=0, kind=int, doc="seed of the forces (part of the scenario)")

    def coefficients(self, Ts: float) -> np.ndarray:
        """Kernel layout for the control sample ``Ts``: ``a = exp(−Ts/T)`` and
        ``σ√(1 − a²)`` per axis, σ per axis, the seed."""
        a = [math.exp(-Ts / T) for T in (self.T_u, self.T_v, self.T_r)]
        s = [sig * math.sqrt(1.0 - x * x) for sig, x in zip((self.sigma_u, self.sigma_v,
                                                              self.sigma_r), a, strict=True)]
        # the seed travels as two exact 32-bit halves
        return np.array([*a, *s, self.sigma_u, self.sigma_v, self.sigma_r,
                         float(self.seed & 0xFFFFFFFF), float(self.seed >> 32)],
                        dtype=np.float64)


@kernel
def _splitmix(x):
    x = (x + np.uint64(0x9E3779B97F4A7C15))
    z = x
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@kernel
def normal(seed, k, axis):
    """A standard normal number determined by ``(seed, k, axis)`` alone."""
    base = _splitmix(np.uint64(seed) ^ _splitmix(np.uint64(k) * np.uint64(3)
                                                 + np.uint64(axis)))
    u1 = (float(base >> np.uint64(11)) + 0.5) * (1.0 / 9007199254740992.0)
    u2 = (float(_splitmix(base) >> np.uint64(11)) + 0.5) * (1.0 / 9007199254740992.0)
    return vmath.sqrt(-2.0 * vmath.log(u1)) * vmath.cos(2.0 * math.pi * u2)


@kernel
def uniform(seed, k, stream):
    """A number in (0, 1) determined by ``(seed, k, stream)`` alone (the generator of
    :func:`normal`, on its own streams)."""
    base = _splitmix(np.uint64(seed) ^ _splitmix(np.uint64(k) * np.uint64(3)
                                                 + np.uint64(stream) + np.uint64(1 << 40)))
    return (float(base >> np.uint64(11)) + 0.5) * (1.0 / 9007199254740992.0)


@kernel
def gm_init(p):
    """The stationary distribution at t = 0: ``w_0 = σ ξ_0``; the state is (w_u, w_v, w_r, k)."""
    seed = int(p[9]) + int(p[10]) * 4294967296
    return (p[6] * normal(seed, 0, 0), p[7] * normal(seed, 0, 1), p[8] * normal(seed, 0, 2),
            0.0)


@kernel
def gm_update(t, Ts, state, p):
    """One sample of the three first-order processes."""
    seed = int(p[9]) + int(p[10]) * 4294967296
    k = int(state[3]) + 1
    return (p[0] * state[0] + p[3] * normal(seed, k, 0),
            p[1] * state[1] + p[4] * normal(seed, k, 1),
            p[2] * state[2] + p[5] * normal(seed, k, 2), float(k))


@kernel
def gm_stages(t, h, state, p):
    """The forces of the sample, held over its RK4 stages."""
    w = (state[0], state[1], state[2])
    return w, w, w


class GaussMarkov(Disturbance):
    """Seeded first-order Gauss–Markov forces per axis."""

    name = "gauss-markov"
    description = "first-order Gauss-Markov forces per axis, seeded, one update per sample"
    source = "Fossen 2011, Handbook of Marine Craft Hydrodynamics, sec. 8.2"
    params_class = GaussMarkovParams
    state_names = ("w_u", "w_v", "w_r", "gm_sample")
    kernels = {"init": gm_init, "update": gm_update, "stages": gm_stages}

    @classmethod
    def kernel_params(cls, params: GaussMarkovParams, scenario: Any) -> tuple:
        """The coefficients at the scenario's control sample ``simulation.Ts``."""
        return tuple(float(x) for x in params.coefficients(scenario.simulation.Ts))
