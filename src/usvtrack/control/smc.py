"""``smc``: LOS guidance with integral sliding-mode heading and surge-speed laws and a boundary
layer (docs/controllers.md §smc).

Slotine & Li, *Applied Nonlinear Control* (1991), ch. 7: a sliding surface ``s = 0`` on which the
error decays, an equivalent control from the nominal model and a switching term ``K sat(s/φ)``
whose boundary layer ``φ`` trades the chattering of ``sign(s)`` for a bounded error inside the
layer (§7.2); the integral form of the surface (§7.1) removes the steady error the layer would
leave. Applied to the heading and speed of a ship as in Fossen 2011, *Handbook of Marine Craft
Hydrodynamics and Motion Control*, ch. 13 (sliding-mode control, heading autopilot). It knows the
nominal ``m11, m22, m33`` (its own where set, else the vessel's diagonal) and its own nominal
linear damping ``d_u, d_r`` (defaults: the paper vessel's linear terms).

Guidance (:mod:`usvtrack.control.guidance`) gives ``ψ_ref``, its rate ``r_ref = ψ̇_los`` (the
sideslip's rate not included) and ``u_d``. Then

* heading: ``ψ_e = wrap(ψ_ref − ψ)``, ``r̃ = r_ref − r``, ``ż_ψ = ψ_e``,
  ``s_ψ = r̃ + 2λ_ψ ψ_e + λ_ψ² z_ψ`` (= ``(d/dt + λ_ψ)² ∫ψ_e``),
  ``τ_r = m33 (2λ_ψ r̃ + λ_ψ² ψ_e + K_ψ sat(s_ψ/φ_ψ)) − (m11 − m22) u v + d_r r``,
  so that ``ṡ_ψ = −K_ψ sat(s_ψ/φ_ψ) + Δ_ψ`` with ``Δ_ψ = ṙ_ref + (d_33(r) − d_r) r/m33`` (the
  unmodelled rest; the surface is reached and kept while ``K_ψ > |Δ_ψ|``: the sliding
  condition of Slotine & Li, §7.1);
* surge: ``u_e = u_d − u``, ``ż_u = u_e``, ``s_u = u_e + λ_u z_u``,
  ``τ_u = m11 (λ_u u_e + K_u sat(s_u/φ_u)) − m22 v r + d_u u``, so that
  ``ṡ_u = −K_u sat(s_u/φ_u) + u̇_d + (d_11(u) − d_u) u/m11``;
* anti-windup: the integral's share of each surface is clamped to the boundary layer,
  ``|λ_ψ² z_ψ| ≤ φ_ψ``, ``|λ_u z_u| ≤ φ_u`` (inside the layer, where the integral acts, it can
  move the surface across the whole layer and no further); forward Euler over one sample.

Inside the layers the law is linear (a PID-like law with model compensation), and at rest
``ż = 0`` gives ``ψ_e = u_e = 0``: on lines and circles the equilibrium is exact tracking, as for
``pid-los``.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..core.jit import kernel
from ..core.kernels import wrap_angle
from ..core.params import param
from ..core.status import D_NONE, OK
from .guidance import (
    GUIDANCE_SIGNALS,
    GUIDANCE_TUNING,
    N_GUIDANCE,
    GuidanceParams,
    LOSBaseline,
    clamp,
    integrate_clamped,
    los_guidance,
    nominal_inertia,
)

__all__ = ["SMCParams", "SlidingMode", "smc_init", "smc_step", "sat"]

_GAINS = ("lambda_psi", "K_psi", "phi_psi", "lambda_u", "K_u", "phi_u", "d_u", "d_r")
LAM_PSI, K_PSI, PHI_PSI, LAM_U, K_U, PHI_U, D_U, D_R = range(N_GUIDANCE,
                                                              N_GUIDANCE + len(_GAINS))


@dataclass(frozen=True)
class SMCParams(GuidanceParams):
    """Surfaces, switching gains and boundary layers of the heading and surge sliding modes."""

    gains = _GAINS

    lambda_psi: float = param(1.0, lo=0.0, lo_open=True, unit="rad/s",
                              doc="heading surface (d/dt + lambda_psi)^2 of the integral error")
    K_psi: float = param(2.0, lo=0.0, lo_open=True, unit="rad/s^2",
                         doc="heading switching gain (per m33)")
    phi_psi: float = param(0.5, lo=0.0, lo_open=True, unit="rad/s",
                           doc="heading boundary layer width")
    lambda_u: float = param(0.2, lo=0.0, unit="1/s",
                            doc="surge surface s_u = u_e + lambda_u z_u (0: no integral)")
    K_u: float = param(0.5, lo=0.0, lo_open=True, unit="m/s^2",
                       doc="surge switching gain (per m11)")
    phi_u: float = param(0.5, lo=0.0, lo_open=True, unit="m/s", doc="surge boundary layer width")
    d_u: float = param(0.0358, lo=0.0, doc="nominal linear surge damping the law cancels")
    d_r: float = param(0.0308, lo=0.0, doc="nominal linear yaw damping the law cancels")
    m11: float = nominal_inertia("surge")
    m22: float = nominal_inertia("sway")
    m33: float = nominal_inertia("yaw")



@kernel
def sat(x):
    """The boundary layer's saturation: ``x`` clipped to ``[−1, 1]`` (Slotine & Li, §7.2)."""
    return clamp(x, -1.0, 1.0)


@kernel
def smc_init(t, eta_nu, ref, track, pm, pk):
    """The integrals start at zero: ``(z_ψ, z_u) = (0, 0)``."""
    return OK, D_NONE, (0.0, 0.0)


@kernel
def smc_step(t, Ts, eta_nu, ref, track, state, pm, pk):
    """One sample of the law of the module docstring (the Controller contract)."""
    u, v, r = eta_nu[3], eta_nu[4], eta_nu[5]
    m11, m22, m33 = pm
    z_psi, z_u = state
    psi_los, r_ref, psi_ref, beta, s_e, e_c, u_d = los_guidance(eta_nu, ref, track, pk)
    lam, lam_u = pk[LAM_PSI], pk[LAM_U]
    psi_e = wrap_angle(psi_ref - eta_nu[2])
    r_t = r_ref - r
    s_psi = r_t + 2.0 * lam * psi_e + lam * lam * z_psi  # (d/dt + lambda)^2 of the integral
    tau_r = (m33 * (2.0 * lam * r_t + lam * lam * psi_e + pk[K_PSI] * sat(s_psi / pk[PHI_PSI]))
             - (m11 - m22) * u * v + pk[D_R] * r)  # equivalent control + switching
    u_e = u_d - u
    s_u = u_e + lam_u * z_u
    tau_u = (m11 * (lam_u * u_e + pk[K_U] * sat(s_u / pk[PHI_U])) - m22 * v * r
             + pk[D_U] * u)
    nxt = (integrate_clamped(z_psi, psi_e, Ts, lam * lam, pk[PHI_PSI]),
           integrate_clamped(z_u, u_e, Ts, lam_u, pk[PHI_U]))
    sig = (psi_los, psi_ref, beta, s_e, e_c, u_d, psi_e, u_e, r_t, s_psi, s_u)
    return OK, D_NONE, tau_u, tau_r, sig, nxt


class SlidingMode(LOSBaseline):
    """LOS guidance + integral sliding-mode heading and surge laws with boundary layers
    (nominal model ``m11, m22, m33`` and the law's own ``d_u, d_r``)."""

    name = "smc"
    description = ("LOS guidance, integral sliding-mode heading and surge speed with a "
                   "boundary layer; a textbook baseline")
    source = ("Slotine & Li 1991, Applied Nonlinear Control, ch. 7; Fossen 2011, Handbook of "
              "Marine Craft Hydrodynamics and Motion Control, ch. 10 (LOS), ch. 13 (SMC)")
    params_class = SMCParams
    state_names = ("z_psi", "z_u")
    signal_names = GUIDANCE_SIGNALS + ("psi_e", "u_e", "r_e", "s_psi", "s_u")
    kernels = {"init": smc_init, "step": smc_step}
    command_equation = ("tau_r = m33 (2 lambda r_e + lambda^2 psi_e + K_psi sat(s_psi/phi_psi)) "
                        "- (m11 - m22) u v + d_r r, "
                        "tau_u = m11 (lambda_u u_e + K_u sat(s_u/phi_u)) - m22 v r + d_u u")
    state_equation = "z_psi' = psi_e, z_u' = u_e (clamped to the boundary layers)"
    tuning = {**GUIDANCE_TUNING, "lambda_psi": (0.1, 5.0, "log"), "K_psi": (0.1, 20.0, "log"),
              "phi_psi": (0.02, 2.0, "log"), "lambda_u": (0.01, 1.0, "log"),
              "K_u": (0.05, 5.0, "log"), "phi_u": (0.02, 2.0, "log")}
