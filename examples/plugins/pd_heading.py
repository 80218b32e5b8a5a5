"""A researcher's own controller, outside the package: PD heading + P surge toward the target.

The law (a textbook autopilot, e.g. Fossen 2011, ch. 12, reduced to its simplest form):

* line of sight ``ψ_los = atan2(y_e, x_e)`` to the reference point, heading error
  ``ψ_e = wrap(ψ_los − ψ)``;
* PD heading: ``τ_r = m33 (k_p ψ_e − k_d r)``;
* P surge toward the target: ``u_ref = U_ref + k_R R_e`` (the reference's speed plus a closing
  speed), ``τ_u = m11 k_u (u_ref − u)``.

It has no state, so it adds no state columns; it logs ``psi_los``, ``psi_e`` and ``u_ref``.
Select it in a scenario file with ``[controller] name = "pd_heading:PDHeading"`` (this folder on
``PYTHONPATH``), or install this folder (``pip install -e examples/plugins``) and use the name its
entry point declares, ``name = "pd-heading"``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

import usvtrack
from usvtrack import Controller, Params, kernel, param, wrap_angle

OK = int(usvtrack.Status.OK)  # kernels return plain integer status codes
NO_DETAIL = 0


@dataclass(frozen=True)
class PDHeadingParams(Params):
    """Gains of the PD heading and P surge law."""

    section = "controller"
    k_p: float = param(1.0, lo=0.0, lo_open=True, unit="1/s^2", doc="heading P gain")
    k_d: float = param(2.0, lo=0.0, unit="1/s", doc="heading D gain (on r)")
    k_u: float = param(1.0, lo=0.0, lo_open=True, unit="1/s", doc="surge P gain")
    k_R: float = param(0.1, lo=0.0, unit="1/s", doc="closing speed per metre of distance")
    u_max: float = param(2.0, lo=0.0, lo_open=True, unit="m/s", doc="largest u_ref")

    def to_array(self) -> np.ndarray:
        return np.array([self.k_p, self.k_d, self.k_u, self.k_R, self.u_max])


@kernel
def pd_init(t, eta_nu, ref, track, pm, pk):
    """No state."""
    return OK, NO_DETAIL, ()


@kernel
def pd_step(t, Ts, eta_nu, ref, track, state, pm, pk):
    """One sample of the law (the Controller contract of usvtrack.core.component)."""
    k_p, k_d, k_u, k_R, u_max = pk
    psi, u, r = eta_nu[2], eta_nu[3], eta_nu[5]
    x_e, y_e, R_e = track[0], track[1], track[2]
    psi_los = math.atan2(y_e, x_e)
    psi_e = wrap_angle(psi_los - psi)
    U_ref = math.sqrt(ref[3] * ref[3] + ref[4] * ref[4])
    u_ref = min(U_ref + k_R * R_e, u_max)
    tau_u = pm[0] * k_u * (u_ref - u)
    tau_r = pm[2] * (k_p * psi_e - k_d * r)
    return OK, NO_DETAIL, tau_u, tau_r, (psi_los, psi_e, u_ref), state


class PDHeading(Controller):
    """PD heading + P surge toward the reference point."""

    name = "pd-heading"
    description = "PD heading on the line of sight + P surge with closing speed (example)"
    source = "Fossen 2011, ch. 12 (simplified); usvtrack examples/plugins"
    params_class = PDHeadingParams
    signal_names = ("psi_los", "psi_e", "u_ref")
    kernels = {"init": pd_init, "step": pd_step}
    command_equation = "tau_u = m11 k_u (u_ref - u), tau_r = m33 (k_p psi_e - k_d r)"
