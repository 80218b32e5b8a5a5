"""The Maritime Robotics Otter USV as a 3-DOF (surge, sway, yaw) model in the general form.

    η̇ = R(ψ) ν,   M ν̇ + C(ν) ν + D(ν) ν = τ + τ_w,   τ = (τ_u, τ_v, τ_r)

a reduction, derived here, of Fossen's 6-DOF Otter: ``otter.m`` of the MSS toolbox (revision
2026-04-20, ``CRAFT/USV/models/otter.m``) and ``otter.py`` of the Python Vehicle Simulator (PVS,
revision 2024-03-11); Fossen, *Handbook of Marine Craft Hydrodynamics and Motion Control*, 2nd
ed., Wiley 2021. Coordinate origin CO midships on the centreline, x forward, y starboard. All
numbers SI; every one below is a fact of the sources or is derived from them here.

**Vessel.** L = 2.0 m, B = 1.08 m; hull m = 55 kg with its CG at x = 0.2 m and yaw radius of
gyration R66 = 0.25 L = 0.5 m; payload m_p = 25 kg, a point mass at r_p = (0.05, 0, −0.35) m
(PVS ``otter.py`` and MSS ``SIMotter.m``). Two pontoons, beam 0.25 m, block coefficient 0.4, so
the draft is T = ∇ / (2 · 0.4 · 0.25 · L) = 0.19512 m with ∇ = (m + m_p)/ρ, ρ = 1025 kg/m³.

**Rigid body at the CO.** m_t = m + m_p = 80 kg; x_g = (m · 0.2 + m_p · 0.05)/m_t = 0.153125 m.
The yaw inertia about the total CG (the 2026-04-20 fix of ``otter.m``: hull and payload are moved
to the *total* CG by the parallel-axis theorem) is I_g = m R66² + m (0.2 − x_g)² + m_p (0.05 −
x_g)² = 14.13672 kg m², and about the CO I_z = I_g + m_t x_g² = m R66² + m · 0.2² + m_p · 0.05² =
16.0125 kg m² (the H-matrix transform of Fossen 2021, §3.3, restricted to surge, sway, yaw).
The y and z coordinates do not enter the 3-DOF block (y = 0 for both masses).

**Added mass** (both sources' "best practice", diagonal): X_u̇ = −2.7 ρ ∇_h^(5/3) / L² with
∇_h = m/ρ (Söding 1982, MSS ``addedMassSurge(m, L, rho)``, hull mass only as MSS passes it) =
−5.28152 kg; Y_v̇ = −1.5 m = −82.5 kg; N_ṙ = −1.7 I_g = −24.03242 kg m²; Y_ṙ = N_v̇ = 0. So

    m11 = m_t − X_u̇ = 85.28152,  m22 = m_t − Y_v̇ = 162.5,
    m23 = m_t x_g − Y_ṙ = 12.25,  m33 = I_z − N_ṙ = 40.04492.

Choice: MSS (2026), not PVS. PVS has X_u̇ = −0.1 m = −5.5 kg and the pre-2026 inertia, which
moves the hull mass to the total CG and then applies the CG→CO transform a second time
(m33 = 42.65145); MSS's is the parallel-axis theorem done once, so its m33 is the physical one.

**Damping** D(ν) = D_lin + D_n(ν) + D_cf(ν), all on the relative velocity:

* surge: d11 = X_u = 24.4 g / U_max = 77.55443 N s/m (Fossen's X_u = −24.4 g/U_max: the bollard
  pull 24.4 kgf of both propellers holds U_max = 6 kn = 6 · 0.5144 m/s; no nonlinear surge term);
* sway: Y_v = m22 / T_sway = 162.5 N s/m with T_sway = 1 s (MSS's Y_v = −M(2,2)/T_sway; the
  6-DOF M(2,2) is m22);
* yaw: N_r (1 + 10 |r|) r with N_r = m33 / T_yaw = 40.04492 N m s, T_yaw = 1 s, so
  N_|r|r = 10 N_r;
* cross-flow drag by strip theory (Fossen's ``crossFlowDrag(L, B_pont, T, ν_r)``, Hoerner's
  2-D coefficient): Y = −Σ k |v + x_i r| (v + x_i r) dx, N = −Σ k x_i |v + x_i r| (v + x_i r) dx
  over the 21 stations x_i = −L/2 + i dx, i = 0 … 20, dx = L/20, exactly the sources' sum, with
  k = ½ ρ T C_d. C_d = 1.00421 is Hoerner's curve at B_pont/(2T) = 0.640625, interpolated
  linearly between the table points (0.558473, 1.08356) and (0.646401, 0.998631) of MSS
  ``Hoerner.m``. The sum is written as the ν-dependent matrix D_cf(ν) = Σ k |v + x_i r|
  [[1, x_i], [x_i, x_i²]] dx in the (v, r) block — symmetric, positive semidefinite, and
  D_cf(ν)ν is the sources' force exactly; its power is Σ k |v + x_i r|³ dx ≥ 0. The 21-station
  rule weights the strip integral ∫_{−L/2}^{L/2} by 21/20 in pure sway and by 1.155 in the pure
  yaw matrix entry; kept, so that the reduction is Fossen's model. As in both sources the sum
  uses one pontoon's beam (0.25 m) and draft, not the two pontoons'. ρ = 1025 (MSS; PVS's
  ``crossFlowDrag`` uses 1026).

νᵀD(ν)ν ≥ 0 for every ν, and C(ν) is skew-symmetric, so with τ = 0 the kinetic energy never
increases.

**C(ν)** is that of M (module :mod:`usvtrack.models.hulls`), which is exactly the surge, sway
and yaw rows of the sources' C_RB + C_A (C_RB by the H-transform from the CG, C_A = m2c(M_A, ν))
at w = p = q = 0; the Munk moment (X_u̇ − Y_v̇) u v is kept, as in both sources (its cancellation
is commented out). A current enters through ν_r as in every model here; the sources' ν̇_c =
−S(ω)ν_c is the same term.

**Dropped** (the 3-DOF reduction sets w = p = q = 0 and keeps the surge, sway and yaw rows): heave,
roll and pitch with their inertia couplings at the CO (sway–roll −m_t z_g = 19.75 kg m, yaw–roll
2.64 kg m², surge–pitch), their C(ν) rows, damping, the restoring forces G η and the payload's
gravity force and moment g_0 (trim); the propeller shaft dynamics and the thrust saturation
(τ is the model's input; the data for an allocation are the module constants below). τ_v is 0
for the two fixed propellers but is kept as the model's sway input (disturbances).

**Propellers** (module constants, for a thrust allocation built elsewhere): thrust ``k n |n|`` per
propeller with k = ``K_POS`` for n > 0 and ``K_NEG`` otherwise; propellers at y = ``L_PROP`` =
(−0.395, +0.395) m (left, right), so τ_u = T_1 + T_2, τ_r = −y_1 T_1 − y_2 T_2; shaft speed
limits ``N_MIN`` ≤ n ≤ ``N_MAX`` from the bollard pulls 24.4 kgf forward, 13.6 kgf astern; shaft
time constant ``T_N``; ``TAU_U_MAX`` = 2 K_POS N_MAX² = 24.4 g = 239.364 N and
``TAU_R_MAX`` = 0.395 (K_POS N_MAX² + K_NEG N_MIN²) = 73.624 N m (one propeller full ahead, the
other full astern).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.jit import kernel
from ..core.params import Params, param
from .hulls import GeneralVessel, _check_M, hull_rates
from .paper_vessel import relative

__all__ = ["OtterParams", "Otter", "otter_rhs", "K_POS", "K_NEG", "L_PROP", "T_N", "N_MAX",
           "N_MIN", "TAU_U_MAX", "TAU_R_MAX", "N_STRIPS"]

_G = 9.81  # acceleration of gravity (m/s^2), both sources
_RHO = 1025.0  # density of water (kg/m^3), MSS otter.m

#: propeller thrust coefficient for n > 0, one propeller: thrust = K_POS n|n| (N, n in rad/s)
K_POS = 0.02216 / 2  # MSS otter.m and PVS otter.py: "positive Bollard, one propeller"
#: propeller thrust coefficient for n <= 0, one propeller: thrust = K_NEG n|n|
K_NEG = 0.01289 / 2  # "negative Bollard, one propeller"
#: y-coordinates of the (left, right) propellers from the centreline (m): tau_r = -y1 T1 - y2 T2
L_PROP = (-0.395, 0.395)  # Fossen's l1 = -y_pont, l2 = y_pont
#: propeller shaft time constant (s): n' = (n_c - n) / T_N
T_N = 0.1  # PVS otter.py (2024), MSS SIMotter.m
#: maximum propeller shaft speed (rad/s): K_POS N_MAX^2 = half the 24.4 kgf bollard pull
N_MAX = math.sqrt(0.5 * 24.4 * _G / K_POS)
#: minimum (astern) propeller shaft speed (rad/s): K_NEG N_MIN^2 = half the 13.6 kgf pull
N_MIN = -math.sqrt(0.5 * 13.6 * _G / K_NEG)
#: maximum total surge thrust (N): both propellers at N_MAX
TAU_U_MAX = 2 * K_POS * N_MAX * N_MAX
#: maximum yaw moment (N m): one propeller at N_MAX, the other at N_MIN
TAU_R_MAX = L_PROP[1] * (K_POS * N_MAX * N_MAX + K_NEG * N_MIN * N_MIN)
#: strips of the cross-flow sum (Fossen's crossFlowDrag): N_STRIPS + 1 stations, dx = L/N_STRIPS
N_STRIPS = 20

_L = 2.0  # length (m)
_M_HULL, _X_HULL = 55.0, 0.2  # hull mass (kg) and its CG x (m), both sources
_M_PAY, _X_PAY = 25.0, 0.05  # payload (kg) and its x (m): PVS otter.py, MSS SIMotter.m
_R66 = 0.25 * _L  # yaw radius of gyration of the hull (m)
_U_MAX = 6 * 0.5144  # 6 kn maximum speed (m/s), the sources' knot
_T_SWAY = _T_YAW = 1.0  # time constants in sway and yaw (s), MSS otter.m
_DRAFT = (_M_HULL + _M_PAY) / _RHO / (2 * 0.4 * 0.25 * _L)  # nabla/(2 Cb B_pont L)


def _hoerner() -> float:
    """Hoerner's 2-D cross-flow coefficient at B_pont/(2T): linear interpolation between the
    two points of MSS ``Hoerner.m``'s table that bracket it."""
    (a, ca), (b, cb) = (0.558473, 1.08356), (0.646401, 0.998631)
    x = 0.25 / (2 * _DRAFT)  # B_pont / (2T) = 0.640625, inside [a, b]
    return ca + (cb - ca) * (x - a) / (b - a)


def _inertia() -> tuple[float, float, float, float]:
    """``(m11, m22, m23, m33)`` of hull + payload + added mass at the CO (module docstring)."""
    m_t = _M_HULL + _M_PAY
    x_g = (_M_HULL * _X_HULL + _M_PAY * _X_PAY) / m_t
    I_g = (_M_HULL * _R66**2 + _M_HULL * (_X_HULL - x_g) ** 2
           + _M_PAY * (_X_PAY - x_g) ** 2)  # about the total CG (MSS 2026-04-20)
    I_z = I_g + m_t * x_g**2  # parallel axis to the CO
    X_udot = -2.7 * _RHO * (_M_HULL / _RHO) ** (5 / 3) / _L**2  # Söding (1982), MSS
    Y_vdot, N_rdot = -1.5 * _M_HULL, -1.7 * I_g
    return m_t - X_udot, m_t - Y_vdot, m_t * x_g, I_z - N_rdot


_M11, _M22, _M23, _M33 = _inertia()
_POS = dict(lo=0.0, lo_open=True)
_NONNEG = dict(lo=0.0)


@dataclass(frozen=True)
class OtterParams(Params):
    """Otter USV inertia at the CO and damping coefficients (SI; derivation in the module
    docstring). Damping coefficients are positive (Fossen's X_u, Y_v, N_r are their negatives)."""

    section = "vessel"
    m11: float = param(_M11, **_POS, unit="kg", doc="m_t - X_udot (Soding added mass)")
    m22: float = param(_M22, **_POS, unit="kg", doc="m_t - Y_vdot, Y_vdot = -1.5 m_hull")
    m23: float = param(_M23, unit="kg m", doc="m_t x_g (Y_rdot = 0)")
    m33: float = param(_M33, **_POS, unit="kg m^2", doc="I_z at the CO - N_rdot, "
                       "N_rdot = -1.7 I_g")
    X_u: float = param(24.4 * _G / _U_MAX, **_NONNEG, unit="N s/m",
                       doc="d11: linear surge damping, 24.4 g / U_max (U_max = 6 kn)")
    Y_v: float = param(_M22 / _T_SWAY, **_NONNEG, unit="N s/m",
                       doc="linear sway damping m22 / T_sway (T_sway = 1 s)")
    N_r: float = param(_M33 / _T_YAW, **_NONNEG, unit="N m s",
                       doc="linear yaw damping m33 / T_yaw (T_yaw = 1 s)")
    N_rr: float = param(10 * _M33 / _T_YAW, **_NONNEG, unit="N m s^2",
                        doc="quadratic yaw damping (|r| r): 10 N_r")
    L: float = param(_L, **_POS, unit="m", doc="length of the cross-flow strip integral")
    draft: float = param(_DRAFT, **_NONNEG, unit="m", doc="draft T of the pontoons")
    Cd_2D: float = param(_hoerner(), **_NONNEG, doc="Hoerner 2-D cross-flow drag coefficient")
    rho: float = param(_RHO, **_POS, unit="kg/m^3", doc="density of water (cross-flow drag)")

    def validate(self) -> None:
        _check_M("vessel", self.m22, self.m23, self.m33)

    def to_array(self) -> np.ndarray:
        return np.array([getattr(self, n) for n in self.field_names()], dtype=np.float64)


@kernel
def _cross_flow(v, r, L, k):
    """Entries ``(d22, d23, d33)`` of the cross-flow D_cf(ν) = Σ k |v + x_i r| [[1, x_i],
    [x_i, x_i²]] dx over Fossen's stations x_i = −L/2 + i L/N_STRIPS, i = 0 … N_STRIPS."""
    dx = L / N_STRIPS
    s0 = s1 = s2 = 0.0
    for i in range(N_STRIPS + 1):
        x = -0.5 * L + i * dx
        w = abs(v + x * r) * dx
        s0 += w
        s1 += x * w
        s2 += x * x * w
    return k * s0, k * s1, k * s2


@kernel
def otter_rhs(c, s, nu, tau, current, p):
    """(1) and ``M ν̇_r = τ − C(ν_r)ν_r − D(ν_r)ν_r`` of the Otter (the current through the
    relative velocity, as for the other vessels); returns the 6 derivatives."""
    abs_u, abs_v, r = nu
    u, v, u_c, v_c = relative(c, s, nu, current)
    m11, m22, m23, m33, X_u, Y_v, N_r, N_rr, L, draft, Cd, rho = p
    # cross-flow drag, Fossen's crossFlowDrag with k = rho T Cd_2D / 2, as a matrix (docstring)
    c22, c23, c33 = _cross_flow(v, r, L, 0.5 * rho * draft * Cd)
    d22 = Y_v + c22  # Y_v = m22/T_sway (MSS otter.m) plus cross-flow
    d33 = N_r + N_rr * abs(r) + c33  # N_r (1 + 10|r|) r (MSS otter.m) plus cross-flow
    return hull_rates(c, s, nu, (u, v, u_c, v_c), (m11, m22, m23, m33), tau,
                      ((X_u * u, 0.0), (d22 * v, c23 * r), (c23 * v, d33 * r)))


class Otter(GeneralVessel):
    """Maritime Robotics Otter USV (2.0 m twin-pontoon catamaran), Fossen's model in 3 DOF."""

    name = "otter"
    description = "Otter USV, 2.0 m catamaran, 80 kg: 3-DOF reduction of Fossen's 6-DOF model"
    source = ("Fossen's Python Vehicle Simulator otter.py / MSS otter.m; Fossen 2021, "
              "Handbook of Marine Craft Hydrodynamics and Motion Control, 2nd ed.")
    length = 2.0  # m (Fossen's otter.py)
    params_class = OtterParams
    kernels = {"rhs": otter_rhs}
    equation = "M nu' + C(nu) nu + D(nu) nu = tau (Fossen 2021, Otter in 3 DOF)"

    @classmethod
    def damping_matrix(cls, params: OtterParams, nu) -> np.ndarray:
        """D(ν): the linear diagonal, N_|r|r |r| in yaw and the cross-flow matrix D_cf(ν),
        summed over the stations with NumPy (a second formulation of the kernel's D(ν)ν)."""
        p, (_u, v, r) = params, nu
        x = np.linspace(-0.5 * p.L, 0.5 * p.L, N_STRIPS + 1)
        w = 0.5 * p.rho * p.draft * p.Cd_2D * np.abs(v + x * r) * (p.L / N_STRIPS)
        D = np.diag([p.X_u, p.Y_v, p.N_r + p.N_rr * abs(r)])
        D[1:, 1:] += [[w.sum(), (x * w).sum()], [(x * w).sum(), (x * x * w).sum()]]
        return D
