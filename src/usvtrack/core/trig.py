"""Exact-to-rounding shortcuts for the sines and cosines of the hot loop.

Within one RK4 step every stage angle is a base angle plus a small increment
(``h/2·ψ̇``, ``h/2·R_d``, ``h/2·ω``). :func:`rotate` turns ``(cos θ, sin θ)`` into
``(cos(θ+d), sin(θ+d))`` by the angle-addition formulas; for ``|d| < 1e-3`` it takes ``cos d`` and
``sin d`` from their Taylor series, whose first omitted terms (``d⁶/720 < 2e-21``,
``d⁷/5040``) lie far below half an ulp of the kept ones — the value a libm call returns, at a
fraction of its cost. Larger increments call ``math.cos``/``math.sin``.
"""

from __future__ import annotations

from . import vmath
from .jit import kernel

__all__ = ["rotate"]

SMALL = 1e-3


@kernel
def rotate(c, s, d):
    """``(cos(θ + d), sin(θ + d))`` from ``c = cos θ``, ``s = sin θ``."""
    if abs(d) < SMALL:
        d2 = d * d
        cd = 1.0 - d2 * (0.5 - d2 * (1.0 / 24.0))
        sd = d * (1.0 - d2 * (1.0 / 6.0 - d2 * (1.0 / 120.0)))
    else:
        cd = vmath.cos(d)
        sd = vmath.sin(d)
    return c * cd - s * sd, s * cd + c * sd
