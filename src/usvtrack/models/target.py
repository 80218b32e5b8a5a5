"""The virtual target (9) and the tracking errors (10)–(14) (docs/equations.md §2–§3).

The target is a model like the vessel: :func:`target_rhs` returns derivatives only and is
integrated together with the vessel in :mod:`usvtrack.sim.loop`; :func:`target_output` gives the
reference point and its rates at a control sample. :func:`target_state` is the closed form of (9)
for constant velocities, used to check the integrator. The tracking errors (10)–(14) are the same
for every reference and controller.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core import vmath
from ..core.component import Reference
from ..core.jit import kernel
from ..core.kernels import wrap_angle
from ..core.params import Params, param

__all__ = ["TargetParams", "VirtualTarget", "target_rhs", "target_output", "target_state",
           "position_error", "los_errors", "tracking_errors", "wrap_angle"]

U_D, V_D, R_D, X_D0, Y_D0, PSI_D0 = range(6)


@dataclass(frozen=True)
class TargetParams(Params):
    """Constant velocities and initial pose of the virtual target (9)."""

    section = "reference"
    U_d: float = param(0.5, unit="m/s", doc="target surge speed")
    V_d: float = param(0.0, unit="m/s", doc="target sway speed")
    R_d: float = param(0.5 * math.pi / 180.0, unit="rad/s", doc="target yaw rate")
    x_d0: float = param(0.5, unit="m", doc="target initial x")
    y_d0: float = param(0.0, unit="m", doc="target initial y")
    psi_d0: float = param(3.0 * math.pi / 180.0, unit="rad", doc="target initial heading")

    def to_array(self) -> np.ndarray:
        """The parameters in kernel layout (``U_D … PSI_D0``)."""
        return np.array([getattr(self, n) for n in self.field_names()], dtype=np.float64)


@kernel
def target_init(p):
    """η_d(0) = (x_d0, y_d0, ψ_d0)."""
    return p[X_D0], p[Y_D0], p[PSI_D0]


@kernel
def target_rhs(t, c, s, eta_d, p):
    """Right-hand side of (9) (with ``cos ψ_d``: docs/equations.md §2); ``c, s = cos ψ_d, sin ψ_d``.

    Returns ``(ẋ_d, ẏ_d, ψ̇_d)``.
    """
    return p[U_D] * c - p[V_D] * s, p[U_D] * s + p[V_D] * c, p[R_D]


@kernel
def target_output(t, eta_d, p):
    """The reference point and its rates: ``(x_d, y_d, ψ_d, ẋ_d, ẏ_d, ψ̇_d)`` from (9)."""
    psi_d = eta_d[2]
    xd_dot, yd_dot, R_d = target_rhs(t, vmath.cos(psi_d), vmath.sin(psi_d), eta_d, p)
    return eta_d[0], eta_d[1], psi_d, xd_dot, yd_dot, R_d


class VirtualTarget(Reference):
    """The paper's virtual target: a point moving with constant body velocities (9)."""

    name = "target"
    description = "virtual target with constant surge, sway and yaw rates (the paper's (9))"
    source = "Jiang et al. (2021) (9); Do & Pan (2004)"
    params_class = TargetParams
    kernels = {"init": target_init, "rhs": target_rhs, "output": target_output}


def target_state(t: np.ndarray | float, params: TargetParams) -> np.ndarray:
    """Closed-form solution of (9) for constant ``U_d, V_d, R_d``; returns ``[..., 3]``."""
    t = np.asarray(t, dtype=float)
    p = params
    psi = p.psi_d0 + p.R_d * t
    if p.R_d == 0.0:
        c, s = math.cos(p.psi_d0), math.sin(p.psi_d0)
        x = p.x_d0 + (p.U_d * c - p.V_d * s) * t
        y = p.y_d0 + (p.U_d * s + p.V_d * c) * t
    else:
        s0, c0 = math.sin(p.psi_d0), math.cos(p.psi_d0)
        x = p.x_d0 + (p.U_d * (np.sin(psi) - s0) + p.V_d * (np.cos(psi) - c0)) / p.R_d
        y = p.y_d0 + (-p.U_d * (np.cos(psi) - c0) + p.V_d * (np.sin(psi) - s0)) / p.R_d
    return np.stack([x, y, psi], axis=-1)


@kernel
def position_error(x, y, x_d, y_d):
    """(10): ``(x_e, y_e, R_e)``, the position error and the distance to the reference."""
    x_e = x_d - x
    y_e = y_d - y
    return x_e, y_e, vmath.sqrt(x_e * x_e + y_e * y_e)


@kernel
def los_errors(x_e, y_e, R_e, psi, u, v, psi_d, xd_dot, yd_dot, R_d):
    """Line-of-sight errors (11)–(14) and the rate (42) from the position error.

    Returns ``(psi_r, psi_e, psi_r_dot, cos ψ_r, sin ψ_r, cos ψ_e, sin ψ_e)``. For ``R_e = 0``
    the azimuth is the target's heading and its rate the target's yaw rate (Remark 3). The sines
    and cosines follow from (13), ``x_e = R_e cos ψ_r``, ``y_e = R_e sin ψ_r``, and the
    angle-difference formulas (a wrap by 2π changes neither).
    """
    c = vmath.cos(psi)
    s = vmath.sin(psi)
    xe_dot = xd_dot - (u * c - v * s)
    ye_dot = yd_dot - (u * s + v * c)
    if R_e > 0.0:
        psi_r = vmath.atan2(y_e, x_e)  # equals (11) for x_e != 0
        psi_r_dot = (x_e * ye_dot - y_e * xe_dot) / (R_e * R_e)
        cos_r = x_e / R_e  # (13)
        sin_r = y_e / R_e
    else:
        psi_r = psi_d  # Remark 3
        psi_r_dot = R_d
        cos_r = vmath.cos(psi_d)
        sin_r = vmath.sin(psi_d)
    psi_e = wrap_angle(psi_r - psi)
    cos_e = cos_r * c + sin_r * s  # cos(ψ_r − ψ)
    sin_e = sin_r * c - cos_r * s  # sin(ψ_r − ψ)
    return psi_r, psi_e, psi_r_dot, cos_r, sin_r, cos_e, sin_e


@kernel
def tracking_errors(x, y, psi, u, v, x_d, y_d, psi_d, xd_dot, yd_dot, R_d):
    """Errors (10)–(11) and their rates (14), (42): :func:`position_error` then
    :func:`los_errors`, the way a law computes them from the state and the reference; the
    loop calls the two parts (the position error at every sample, the rest in the laws that
    need it), and this composition is what the tests check against closed forms and
    numerical derivatives (tests/test_models.py).

    Returns ``(x_e, y_e, R_e, psi_r, psi_e, psi_r_dot, cos ψ_r, sin ψ_r, cos ψ_e, sin ψ_e)``.
    """
    x_e, y_e, R_e = position_error(x, y, x_d, y_d)
    psi_r, psi_e, psi_r_dot, cos_r, sin_r, cos_e, sin_e = los_errors(
        x_e, y_e, R_e, psi, u, v, psi_d, xd_dot, yd_dot, R_d)
    return x_e, y_e, R_e, psi_r, psi_e, psi_r_dot, cos_r, sin_r, cos_e, sin_e
