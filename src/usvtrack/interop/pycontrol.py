"""python-control interop: a vessel model as a ``control.NonlinearIOSystem``.

The update function is the vessel component's own compiled ``rhs`` (the equations are not
written again), so python-control's linearisation, operating points and simulations act on
exactly the model usvtrack simulates.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..config import Scenario, load_config
from ..core.component import Vessel, component_of
from ..core.params import Params

__all__ = ["to_nlsys", "STATES", "INPUTS"]

STATES = ("x", "y", "psi", "u", "v", "r")
#: the actuated inputs and the disturbance forces (body axes)
INPUTS = ("tau_u", "tau_r", "tau_wu", "tau_wv", "tau_wr")


def to_nlsys(model: Scenario | Params | str, name: str | None = None) -> Any:
    """The vessel of ``model`` as a ``control.NonlinearIOSystem``.

    Parameters
    ----------
    model : Scenario, vessel parameters, or str
        A scenario (its vessel is used), a vessel model's name (``"cybership2"``: its default
        parameters), a preset name or TOML file, or the parameter object of a vessel component
        (``usvtrack.models.paper_vessel.VesselParams()``).
    name : str, optional
        The system's name (default: the vessel component's).

    Returns
    -------
    control.NonlinearIOSystem
        States ``x, y, psi, u, v, r``; inputs ``tau_u, tau_r`` (the commands) and ``tau_wu,
        tau_wv, tau_wr`` (disturbance forces); outputs the states.

    Examples
    --------
    >>> import control, usvtrack
    >>> sys = usvtrack.interop.to_nlsys("paper-I")
    >>> sys.state_labels
    ['x', 'y', 'psi', 'u', 'v', 'r']
    >>> x0, u0 = [0, 0, 0, 0.5, 0, 0], [0.0235, 0, 0, 0, 0]
    >>> lin = control.linearize(sys, x0, u0)
    """
    import control

    if isinstance(model, str):
        from ..core.component import REGISTRIES

        vessels = REGISTRIES["vessel"]
        model = (vessels.get(model).params_class() if model in vessels
                 else load_config(model))
    params = model.vessel if isinstance(model, Scenario) else model
    comp = component_of(params)
    if not issubclass(comp, Vessel):
        raise TypeError(f"{type(params).__name__} is not a vessel's parameters")
    rhs = comp.kernel("rhs")
    p = comp.kernel_params(params, model if isinstance(model, Scenario) else None)

    def updfcn(t, x, u, _params=None):
        psi = float(x[2])
        d = rhs(np.cos(psi), np.sin(psi), (float(x[3]), float(x[4]), float(x[5])),
                (float(u[0]) + float(u[2]), float(u[3]), float(u[1]) + float(u[4])), (0.0, 0.0),
                p)
        return np.array(d)

    return control.nlsys(updfcn, None, inputs=list(INPUTS), outputs=list(STATES),
                         states=list(STATES), name=name or f"usvtrack-{comp.name}")
