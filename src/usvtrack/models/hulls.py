"""Vessel models in the general 3-DOF form of Fossen (2011), beyond the paper's diagonal one.

    η̇ = R(ψ) ν,   M ν̇ + C(ν) ν + D(ν) ν = τ + τ_w,   τ = (τ_u, 0, τ_r)  (underactuated)

with ``M = [[m11, 0, 0], [0, m22, m23], [0, m23, m33]]`` and the Coriolis–centripetal matrix of
that M, ``C(ν) = [[0, 0, −m22 v − m23 r], [0, 0, m11 u], [m22 v + m23 r, −m11 u, 0]]``, which is
skew-symmetric (``νᵀ C ν = 0``). ``M ν̇ = f`` is solved exactly: the sway–yaw block by its 2×2
inverse, so ``m23`` is never dropped. Each model supplies its damping ``D(ν) ν``; the kernels
return derivatives only.

* ``supply`` — the paper's vessel with its off-diagonal terms restored: the non-dimensional
  (bis) model of a 76.2 m supply vessel, Fossen (2011) and ``supply.py`` of Fossen's Python
  Vehicle Simulator: ``m23 = −0.0744``, linear ``d23 = −0.0124``, ``d32 = −0.0041`` added to the
  paper's diagonal D(ν).
* ``cybership2`` — CyberShip II, a 1:70 model of a supply ship (NTNU): Skjetne, Smogeli &
  Fossen, *Modeling, Identification and Control* 25(1), 2004, with the numbers as coded in NTNU's
  colav-simulator and TU Delft's TUD_RL: m = 23.8 kg, I_z = 1.76 kg m², x_g = 0.046 m, added
  mass X_u̇ = −2, Y_v̇ = −10, N_ṙ = −1, so m11 = 25.8, m22 = 33.8, m23 = m x_g = 1.0948,
  m33 = 2.76; nonlinear damping d11 … d33 below.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.component import Vessel
from ..core.jit import kernel
from ..core.params import ConfigError, Params, param
from .paper_vessel import (
    DR,
    DR2,
    DR3,
    DU,
    DU2,
    DU3,
    DV,
    DV2,
    DV3,
    M11,
    M22,
    M33,
    PaperVessel,
    VesselParams,
    relative,
)

__all__ = ["GeneralVessel", "SupplyParams", "SupplyVessel", "CyberShip2Params", "CyberShip2",
           "solve_M", "coriolis"]

_POS = dict(lo=0.0, lo_open=True)


@kernel
def coriolis(m11, m22, m23, u, v, r):
    """``C(ν) ν`` of the general 3-DOF M (skew-symmetric C)."""
    a = m22 * v + m23 * r
    return -a * r, m11 * u * r, a * u - m11 * u * v


@kernel
def solve_M(m11, m22, m23, m33, f0, f1, f2):
    """``ν̇ = M⁻¹ f`` exactly: surge alone, the sway–yaw block by its 2×2 inverse."""
    det = m22 * m33 - m23 * m23
    return f0 / m11, (m33 * f1 - m23 * f2) / det, (m22 * f2 - m23 * f1) / det


@kernel
def _kinematics(c, s, u, v, r):
    return u * c - v * s, u * s + v * c, r


def _check_M(section: str, m22: float, m23: float, m33: float) -> None:
    if not m22 * m33 - m23 * m23 > 0.0:
        raise ConfigError(f"{section}.m23", m23, f"must satisfy m23^2 < m22 m33 = {m22 * m33:g} "
                          "(M must be positive definite)")


@dataclass(frozen=True)
class SupplyParams(VesselParams):
    """The paper's Table 1 (:class:`~usvtrack.models.paper_vessel.VesselParams`) plus the supply
    vessel's off-diagonal inertia and damping."""

    m23: float = param(-0.0744, doc="sway-yaw coupling inertia (m23^2 < m22 m33)")
    d23: float = param(-0.0124, doc="linear sway force from yaw rate (D[1][2])")
    d32: float = param(-0.0041, doc="linear yaw moment from sway (D[2][1])")

    def validate(self) -> None:
        _check_M("vessel", self.m22, self.m23, self.m33)


#: kernel layout of SupplyParams: the paper's 12 (M11 … DR3), then these
M23, D23, D32 = 12, 13, 14


@kernel
def hull_rates(c, s, nu, rel, m, tau, d):
    """The tail every general vessel's ``rhs`` shares: ``M ν̇_r = τ − C(ν_r)ν_r − D(ν_r)ν_r``
    solved exactly (:func:`solve_M`), the kinematics (1) on the absolute ν, and ``ν̇ = ν̇_r +
    (r v_c, −r u_c, 0)`` for a current constant in the earth frame. ``nu`` the absolute
    ``(u, v, r)``, ``rel = (u_r, v_r, u_c, v_c)`` (:func:`relative`), ``m = (m11, m22, m23,
    m33)``, ``d`` the damping forces per axis as two terms ``((a_u, b_u), (a_v, b_v), (a_r,
    b_r))``, subtracted one after the other (their rounding is each model's own)."""
    abs_u, abs_v, r = nu
    u, v, u_c, v_c = rel
    m11, m22, m23, m33 = m
    (a0, b0), (a1, b1), (a2, b2) = d
    cu, cv, cr = coriolis(m11, m22, m23, u, v, r)
    ud, vd, rd = solve_M(m11, m22, m23, m33, tau[0] - cu - a0 - b0, tau[1] - cv - a1 - b1,
                         tau[2] - cr - a2 - b2)
    xd, yd, psid = _kinematics(c, s, abs_u, abs_v, r)
    return xd, yd, psid, ud + r * v_c, vd - r * u_c, rd


@kernel
def supply_rhs(c, s, nu, tau, current, p):
    """(1) and ``M ν̇_r = τ − C(ν_r)ν_r − D(ν_r)ν_r`` of the supply vessel (Fossen 2011,
    §10.3: an irrotational current enters through the relative velocity); returns the 6
    derivatives of ``(η, ν)``."""
    abs_u, abs_v, r = nu
    u, v, u_c, v_c = relative(c, s, nu, current)
    m11, m22, m23, m33 = p[M11], p[M22], p[M23], p[M33]
    du = (p[DU] + p[DU2] * abs(u) + p[DU3] * u * u) * u
    dv = (p[DV] + p[DV2] * abs(v) + p[DV3] * v * v) * v + p[D23] * r
    dr = p[D32] * v + (p[DR] + p[DR2] * abs(r) + p[DR3] * r * r) * r
    return hull_rates(c, s, nu, (u, v, u_c, v_c), (m11, m22, m23, m33), tau,
                      ((du, 0.0), (dv, 0.0), (dr, 0.0)))


class GeneralVessel(Vessel):
    """Base of the models in the general form: M from the parameters m11, m22, m23, m33."""

    #: its ``rhs`` runs on CasADi symbols as written (usvtrack.models.symbolic)
    differentiable = True

    @classmethod
    def mass_matrix(cls, params: Params) -> np.ndarray:
        return np.array([[params.m11, 0, 0], [0, params.m22, params.m23],
                         [0, params.m23, params.m33]])


class SupplyVessel(GeneralVessel):
    """The paper's vessel with m23 and the linear off-diagonal damping restored."""

    name = "supply"
    description = "76.2 m supply vessel (bis model): the paper's vessel with m23, d23, d32"
    source = "Fossen 2011, Handbook of Marine Craft Hydrodynamics; Fossen's PythonVehicleSimulator"
    params_class = SupplyParams
    kernels = {"rhs": supply_rhs}
    equation = "M nu' + C(nu) nu + D(nu) nu = tau (Fossen 2011)"
    bis_length = 76.2
    length = 1.0  # one ship length, the bis unit

    @classmethod
    def damping_matrix(cls, params: SupplyParams, nu) -> np.ndarray:
        """D(ν), written out as a matrix: the paper's diagonal plus d23, d32 (a second
        formulation of the kernel's D(ν)ν)."""
        D = PaperVessel.damping_matrix(params, nu)
        D[1, 2], D[2, 1] = params.d23, params.d32
        return D


@dataclass(frozen=True)
class CyberShip2Params(Params):
    """CyberShip II inertia (SI units) and its nonlinear damping coefficients."""

    section = "vessel"
    m11: float = param(25.8, **_POS, unit="kg", doc="m - X_udot")
    m22: float = param(33.8, **_POS, unit="kg", doc="m - Y_vdot")
    m23: float = param(1.0948, unit="kg m", doc="m x_g - Y_rdot")
    m33: float = param(2.76, **_POS, unit="kg m^2", doc="I_z - N_rdot")
    X_u: float = param(0.72253, doc="d11 = X_u + X_uu |u| + X_uuu u^2")
    X_uu: float = param(1.32742, doc="quadratic surge damping")
    X_uuu: float = param(5.86643, doc="cubic surge damping")
    Y_v: float = param(0.88965, doc="d22 = Y_v + Y_vv |v| + Y_rv |r|")
    Y_vv: float = param(36.47287, doc="quadratic sway damping")
    Y_rv: float = param(0.805, doc="sway damping from |r|")
    Y_r: float = param(7.250, doc="d23 = Y_r + Y_vr |v| + Y_rr |r|")
    Y_vr: float = param(0.845, doc="d23 term in |v|")
    Y_rr: float = param(3.450, doc="d23 term in |r|")
    N_v: float = param(-0.03130, doc="d32 = N_v + N_vv |v| + N_rv |r|")
    N_vv: float = param(-3.95645, doc="d32 term in |v|")
    N_rv: float = param(-0.130, doc="d32 term in |r|")
    N_r: float = param(1.900, doc="d33 = N_r + N_vr |v| + N_rr |r|")
    N_vr: float = param(-0.080, doc="d33 term in |v|")
    N_rr: float = param(0.750, doc="d33 term in |r|")

    def validate(self) -> None:
        _check_M("vessel", self.m22, self.m23, self.m33)

    def to_array(self) -> np.ndarray:
        return np.array([getattr(self, n) for n in self.field_names()], dtype=np.float64)


@kernel
def cybership2_rhs(c, s, nu, tau, current, p):
    """(1) and ``M ν̇_r = τ − C(ν_r)ν_r − D(ν_r)ν_r`` of CyberShip II (the current through the
    relative velocity, as for :func:`supply_rhs`); returns the 6 derivatives."""
    abs_u, abs_v, r = nu
    u, v, u_c, v_c = relative(c, s, nu, current)
    m11, m22, m23, m33 = p[0], p[1], p[2], p[3]
    av, ar = abs(v), abs(r)
    d11 = p[4] + p[5] * abs(u) + p[6] * u * u
    d22 = p[7] + p[8] * av + p[9] * ar
    d23 = p[10] + p[11] * av + p[12] * ar
    d32 = p[13] + p[14] * av + p[15] * ar
    d33 = p[16] + p[17] * av + p[18] * ar
    return hull_rates(c, s, nu, (u, v, u_c, v_c), (m11, m22, m23, m33), tau,
                      ((d11 * u, 0.0), (d22 * v, d23 * r), (d32 * v, d33 * r)))


class CyberShip2(GeneralVessel):
    """CyberShip II (NTNU), 1:70 model of a supply ship."""

    name = "cybership2"
    description = "CyberShip II, 1:70 model supply ship, 1.255 m (NTNU), SI units"
    source = "Skjetne, Smogeli & Fossen, MIC 25(1) 2004; as coded in colav-simulator, TUD_RL"
    length = 1.255  # m, the 1:70 model (TUD_RL, colav-simulator)
    params_class = CyberShip2Params
    kernels = {"rhs": cybership2_rhs}
    equation = "M nu' + C(nu) nu + D(nu) nu = tau (Skjetne et al. 2004)"

    @classmethod
    def damping_matrix(cls, params: CyberShip2Params, nu) -> np.ndarray:
        """D(ν) of Skjetne et al. (2004), written out as a matrix."""
        p, (u, v, r) = params, nu
        av, ar = abs(v), abs(r)
        return np.array([
            [p.X_u + p.X_uu * abs(u) + p.X_uuu * u * u, 0, 0],
            [0, p.Y_v + p.Y_vv * av + p.Y_rv * ar, p.Y_r + p.Y_vr * av + p.Y_rr * ar],
            [0, p.N_v + p.N_vv * av + p.N_rv * ar, p.N_r + p.N_vr * av + p.N_rr * ar]])
