"""The 3-DOF underactuated vessel, equations (1)–(3) with Table 1 (docs/equations.md §1).

The model returns derivatives only; integration lives in :mod:`usvtrack.sim.loop`.

State ``[x, y, psi, u, v, r]``; input: generalized forces ``[X, Y, N]`` acting in surge, sway and
yaw, i.e. ``X = Q(tau_u) + tau_wu``, ``Y = tau_wv``, ``N = Q(tau_r) + tau_wr`` in (2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.component import Vessel
from ..core.jit import kernel, python_twin
from ..core.params import Params, param

__all__ = ["VesselParams", "PaperVessel", "rhs", "kinetic_energy", "damping_power"]

# layout of the parameter array used by the compiled kernels
M11, M22, M33, DU, DU2, DU3, DV, DV2, DV3, DR, DR2, DR3 = range(12)

_POS = dict(lo=0.0, lo_open=True)
_NONNEG = dict(lo=0.0)


@dataclass(frozen=True)
class VesselParams(Params):
    """Inertia and damping of the vessel (Table 1; dimensionless ship model)."""

    section = "vessel"
    m11: float = param(1.1274, **_POS, doc="surge inertia incl. added mass")
    m22: float = param(1.8902, **_POS, doc="sway inertia incl. added mass")
    m33: float = param(0.1278, **_POS, doc="yaw inertia incl. added inertia")
    d_u: float = param(0.0358, **_NONNEG, doc="linear surge damping")
    d_u2: float = param(0.0179, **_NONNEG, doc="quadratic surge damping (|u| u)")
    d_u3: float = param(0.00895, **_NONNEG, doc="cubic surge damping (|u|^2 u)")
    d_v: float = param(0.1183, **_NONNEG, doc="linear sway damping")
    d_v2: float = param(0.05915, **_NONNEG, doc="quadratic sway damping")
    d_v3: float = param(0.029575, **_NONNEG, doc="cubic sway damping")
    d_r: float = param(0.0308, **_NONNEG, doc="linear yaw damping")
    d_r2: float = param(0.0154, **_NONNEG, doc="quadratic yaw damping")
    d_r3: float = param(0.0077, **_NONNEG, doc="cubic yaw damping")

    def to_array(self) -> np.ndarray:
        """The parameters in kernel layout (``M11 … DR3``)."""
        return np.array([getattr(self, n) for n in self.field_names()], dtype=np.float64)


@kernel
def relative(c, s, nu, current):
    """``(u_r, v_r, u_c, v_c)``: the relative velocity ``ν_r = ν − ν_c`` and the body-frame
    current ``ν_c = R(ψ)ᵀ V_c`` of an earth-frame current ``V_c`` (Fossen 2011, §10.3)."""
    u_c = c * current[0] + s * current[1]
    v_c = c * current[1] - s * current[0]
    return nu[0] - u_c, nu[1] - v_c, u_c, v_c


@kernel
def paper_rhs(c, s, nu, tau, current, p):
    """Right-hand side of (1)–(2); returns ``(ẋ, ẏ, ψ̇, u̇, v̇, ṙ)``.

    ``c, s = cos ψ, sin ψ``; ``nu = (u, v, r)``; ``tau = (X, Y, N)``; ``current = (V_cx,
    V_cy)`` an irrotational earth-frame current, entering through the relative velocity
    ``ν_r = ν − ν_c`` (Fossen 2011, §10.3; zero in the paper); ``p`` is the kernel parameter
    tuple of :class:`VesselParams`.
    """
    u, v, r = nu
    X, Y, N = tau
    ur, vr, u_c, v_c = relative(c, s, nu, current)
    m11 = p[M11]
    m22 = p[M22]
    m33 = p[M33]
    # (3): f_u = (d_u u + d_u2 |u| u + d_u3 |u|^2 u) / m11, likewise f_v, f_r (on ν_r)
    fu = damping(p[DU], p[DU2], p[DU3], ur) * ur / m11
    fv = damping(p[DV], p[DV2], p[DV3], vr) * vr / m22
    fr = damping(p[DR], p[DR2], p[DR3], r) * r / m33
    x_dot = u * c - v * s  # (1)
    y_dot = u * s + v * c
    psi_dot = r
    # (2) on ν_r, plus ν̇_c = (r v_c, −r u_c, 0) of a current constant in the earth frame
    u_dot = (m22 / m11) * vr * r - fu + X / m11 + r * v_c
    v_dot = -(m11 / m22) * ur * r - fv + Y / m22 - r * u_c
    r_dot = ((m11 - m22) / m33) * ur * vr - fr + N / m33
    return x_dot, y_dot, psi_dot, u_dot, v_dot, r_dot


class PaperVessel(Vessel):
    """The paper's vessel: diagonal M and D(ν) with linear, quadratic and cubic terms."""

    name = "paper"
    description = "the paper's 3-DOF ship model, diagonal inertia and damping (Table 1)"
    source = "Jiang et al. (2021) (1)-(3), Table 1"
    params_class = VesselParams
    kernels = {"rhs": paper_rhs}
    equation = "(1)-(2)"
    #: its ``rhs`` runs on CasADi symbols as written (usvtrack.models.symbolic)
    differentiable = True
    #: Fossen's non-dimensional model of a 76.2 m supply vessel (docs/models.md)
    bis_length = 76.2
    length = 1.0  # one ship length, the bis unit

    @classmethod
    def mass_matrix(cls, params: VesselParams) -> np.ndarray:
        return np.diag([params.m11, params.m22, params.m33])

    @classmethod
    def damping_matrix(cls, params: VesselParams, nu) -> np.ndarray:
        """D(ν) of (3), diagonal (:func:`damping`, the kernel's own function)."""
        return np.diag(_coefficients(params, *(float(x) for x in nu)))


def rhs(t: float, state: np.ndarray, forces: np.ndarray, params: VesselParams) -> np.ndarray:
    """Vessel derivative ``f(t, state, input, params) -> state_dot``.

    Parameters
    ----------
    t : float
        Time (the model is time-invariant; kept for the standard signature).
    state : array_like, shape (6,)
        ``[x, y, psi, u, v, r]``.
    forces : array_like, shape (3,)
        Generalized forces ``[X, Y, N]`` in surge, sway and yaw.
    params : VesselParams

    Returns
    -------
    ndarray, shape (6,)
    """
    return PaperVessel.rhs(t, state, forces, params)


def kinetic_energy(nu: np.ndarray, params: VesselParams) -> np.ndarray:
    """Kinetic energy ``(m11 u² + m22 v² + m33 r²)/2`` of body velocities ``nu[..., 3]``."""
    nu = np.asarray(nu, dtype=float)
    return 0.5 * (params.m11 * nu[..., 0] ** 2 + params.m22 * nu[..., 1] ** 2
                  + params.m33 * nu[..., 2] ** 2)


def damping_power(nu: np.ndarray, params: VesselParams) -> np.ndarray:
    """Power dissipated by damping, ``Σ (d + d2|·| + d3|·|²)·²`` ≥ 0 (closed form of −dE/dt)."""
    nu = np.asarray(nu, dtype=float)
    u, v, r = nu[..., 0], nu[..., 1], nu[..., 2]
    du, dv, dr = _coefficients(params, u, v, r)
    return du * u * u + dv * v * v + dr * r * r


@kernel
def damping(d1, d2, d3, x):
    """A diagonal entry of D(ν) in (3): ``d1 + d2 |x| + d3 x²`` (the paper's linear, quadratic
    and cubic damping of one axis)."""
    return d1 + d2 * abs(x) + d3 * x * x


def _coefficients(p: VesselParams, u, v, r) -> tuple:
    """The diagonal of D(ν) for ``u, v, r`` (numbers or arrays): :func:`damping` run as
    Python, the equation the kernel compiles."""
    d = python_twin(damping)
    return (d(p.d_u, p.d_u2, p.d_u3, u), d(p.d_v, p.d_v2, p.d_v3, v),
            d(p.d_r, p.d_r2, p.d_r3, r))
