"""``pid-los``: LOS guidance, a PID heading autopilot and a PI surge-speed loop with feed-forward
(docs/controllers.md §pid-los).

The textbook baseline (Fossen 2011, *Handbook of Marine Craft Hydrodynamics and Motion Control*,
ch. 10 for the LOS guidance, ch. 12 for the PID heading autopilot and the speed controller with
feed-forward). It knows the nominal inertias ``m11, m33`` (its own ``m11 … m33`` where set, else
the vessel's diagonal) and its own nominal linear surge damping ``d_u`` (default: the paper
vessel's linear term), nothing else of the vessel:

* guidance (:mod:`usvtrack.control.guidance`): ``ψ_ref``, ``u_d``;
* heading: ``ψ_e = wrap(ψ_ref − ψ)``,
  ``τ_r = m33 (k_p ψ_e + k_i z_ψ − k_d r)`` (derivative on the measured ``r``: no derivative
  kick when the LOS angle jumps), ``ż_ψ = ψ_e``;
* surge: ``u_e = u_d − u``, ``τ_u = d_u u_d + m11 (k_u u_e + k_iu z_u)``, ``ż_u = u_e``
  (feed-forward of the damping at the desired speed, PI on the speed error);
* anti-windup: each integrator is clamped so that its action stays within ``±i_r_max``
  (``|k_i z_ψ|``, rad/s²) and ``±i_u_max`` (``|k_iu z_u|``, m/s²); the integrators advance by
  forward Euler over one sample.

With its integrators, the loop's equilibria on a line and on a circle are exact tracking:
``ψ_e = u_e = 0`` at rest (the heading loop is of type 2, so a steadily turning ``ψ_ref`` is
followed without error) and the guidance makes ``R_e = 0`` consistent with both (see
:mod:`usvtrack.control.guidance`).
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
    integrate_clamped,
    los_guidance,
    nominal_inertia,
)

__all__ = ["PIDLOSParams", "PIDLOS", "pid_los_init", "pid_los_step"]

_GAINS = ("k_p", "k_i", "k_d", "i_r_max", "k_u", "k_iu", "i_u_max", "d_u")
K_P, K_I, K_D, I_R_MAX, K_U, K_IU, I_U_MAX, D_U = range(N_GUIDANCE, N_GUIDANCE + len(_GAINS))


@dataclass(frozen=True)
class PIDLOSParams(GuidanceParams):
    """Gains of the PID heading autopilot and the PI speed loop (defaults: Fossen's pole
    placement ``k_p = ω_n², k_d = 2ζω_n, k_i = ω_n k_p/10`` with ``ω_n = 5`` rad/s,
    ``ζ = 1``, which keep the linearized loop of the paper's vessel, directionally unstable
    through its Munk moment, stable on a line from U = 0.25 to 1 m/s; the surge loop at
    1 rad/s)."""

    gains = _GAINS

    k_p: float = param(25.0, lo=0.0, lo_open=True, unit="1/s^2", doc="heading P gain (per m33)")
    k_i: float = param(12.5, lo=0.0, unit="1/s^3", doc="heading I gain (per m33; 0: off)")
    k_d: float = param(10.0, lo=0.0, unit="1/s", doc="heading D gain on the measured r (per m33)")
    i_r_max: float = param(2.0, lo=0.0, lo_open=True, unit="rad/s^2",
                           doc="anti-windup: |k_i z_psi| <= i_r_max")
    k_u: float = param(1.0, lo=0.0, lo_open=True, unit="1/s", doc="surge P gain (per m11)")
    k_iu: float = param(0.2, lo=0.0, unit="1/s^2", doc="surge I gain (per m11; 0: off)")
    i_u_max: float = param(0.5, lo=0.0, lo_open=True, unit="m/s^2",
                           doc="anti-windup: |k_iu z_u| <= i_u_max")
    d_u: float = param(0.0358, lo=0.0,
                       doc="nominal linear surge damping of the feed-forward d_u u_d")
    m11: float = nominal_inertia("surge")
    m22: float = nominal_inertia("sway")
    m33: float = nominal_inertia("yaw")



@kernel
def pid_los_init(t, eta_nu, ref, track, pm, pk):
    """The integrators start empty: ``(z_ψ, z_u) = (0, 0)``."""
    return OK, D_NONE, (0.0, 0.0)


@kernel
def pid_los_step(t, Ts, eta_nu, ref, track, state, pm, pk):
    """One sample of the law of the module docstring (the Controller contract)."""
    r, u = eta_nu[5], eta_nu[3]
    m11, m33 = pm[0], pm[2]
    z_psi, z_u = state
    psi_los, _psi_los_dot, psi_ref, beta, s_e, e_c, u_d = los_guidance(eta_nu, ref, track, pk)
    psi_e = wrap_angle(psi_ref - eta_nu[2])
    u_e = u_d - u
    tau_r = m33 * (pk[K_P] * psi_e + pk[K_I] * z_psi - pk[K_D] * r)  # PID, D on measured r
    tau_u = pk[D_U] * u_d + m11 * (pk[K_U] * u_e + pk[K_IU] * z_u)  # feed-forward + PI
    nxt = (integrate_clamped(z_psi, psi_e, Ts, pk[K_I], pk[I_R_MAX]),
           integrate_clamped(z_u, u_e, Ts, pk[K_IU], pk[I_U_MAX]))
    sig = (psi_los, psi_ref, beta, s_e, e_c, u_d, psi_e, u_e)
    return OK, D_NONE, tau_u, tau_r, sig, nxt


class PIDLOS(LOSBaseline):
    """LOS guidance + PID heading autopilot + PI surge speed with feed-forward (nominal model
    ``m11, m33`` and the law's own ``d_u``)."""

    name = "pid-los"
    description = ("LOS guidance (lookahead, crab), PID heading autopilot, PI surge speed with "
                   "feed-forward; a textbook baseline")
    source = ("Fossen 2011, Handbook of Marine Craft Hydrodynamics and Motion Control, ch. 10 "
              "(LOS guidance), ch. 12 (PID heading autopilot, speed control)")
    params_class = PIDLOSParams
    state_names = ("z_psi", "z_u")
    signal_names = GUIDANCE_SIGNALS + ("psi_e", "u_e")
    kernels = {"init": pid_los_init, "step": pid_los_step}
    command_equation = ("tau_r = m33 (k_p psi_e + k_i z_psi - k_d r), "
                        "tau_u = d_u u_d + m11 (k_u u_e + k_iu z_u)")
    state_equation = "z_psi' = psi_e, z_u' = u_e (clamped)"
    tuning = {**GUIDANCE_TUNING, "k_p": (1.0, 100.0, "log"), "k_i": (0.1, 50.0, "log"),
              "k_d": (0.5, 40.0, "log"), "k_u": (0.1, 10.0, "log"),
              "k_iu": (0.005, 1.0, "log")}
