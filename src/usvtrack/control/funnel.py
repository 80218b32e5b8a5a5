"""Prescribed performance: the performance function and the tangent transform (15)–(19).

``b1(t) = (b0 − b∞) e^(−l t) + b∞``; ``R_n = R_e/b1`` (16); ``R_t = tan(π R_n / 2)`` (17);
``Γ_R = π (1 + R_t²)/(2 b1)`` (19). The transform is only defined for ``R_n < 1``: at or beyond the
bound :func:`transform` reports a violation instead of returning a meaningless number.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core import vmath
from ..core.jit import kernel
from ..core.params import ConfigError, Params, param

__all__ = ["PerformanceParams", "b1", "transform", "performance_bound"]

B0, B_INF, L = range(3)


@dataclass(frozen=True)
class PerformanceParams(Params):
    """Performance function ``b1(t)`` (paper: b0 = 30, b∞ = 0.05, l = 0.1)."""

    section = "performance"
    b0: float = param(30.0, lo=0.0, lo_open=True, unit="m", doc="initial bound b1(0)")
    b_inf: float = param(0.05, lo=0.0, lo_open=True, unit="m", doc="final bound b1(∞), <= b0")
    l: float = param(0.1, lo=0.0, unit="1/s", doc="decay rate of the bound")

    def validate(self) -> None:
        if self.b_inf > self.b0:
            raise ConfigError("performance.b_inf", self.b_inf,
                              f"must be <= performance.b0 = {self.b0:g}")

    def to_array(self) -> np.ndarray:
        """The parameters in kernel layout (``B0, B_INF, L``)."""
        return np.array([self.b0, self.b_inf, self.l], dtype=np.float64)


@kernel
def performance_bound(t, p):
    """Returns ``(b1(t), ḃ1(t))``."""
    e = vmath.exp(-p[L] * t)
    return (p[B0] - p[B_INF]) * e + p[B_INF], -p[L] * (p[B0] - p[B_INF]) * e


@kernel
def transform(R_e, b):
    """Tangent transform (16)–(19). Returns ``(ok, R_n, R_t, Γ_R)``; ``ok`` is False if R_n ≥ 1."""
    R_n = R_e / b  # (16)
    if not R_n < 1.0:  # also catches NaN
        return False, R_n, math.inf, math.inf
    R_t = vmath.tan(0.5 * math.pi * R_n)  # (17)
    Gamma_R = math.pi * (1.0 + R_t * R_t) / (2.0 * b)  # (19)
    return True, R_n, R_t, Gamma_R


def b1(t: np.ndarray | float, params: PerformanceParams) -> np.ndarray:
    """Vectorised performance function ``b1(t)``."""
    t = np.asarray(t, dtype=float)
    return (params.b0 - params.b_inf) * np.exp(-params.l * t) + params.b_inf
