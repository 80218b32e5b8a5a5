"""The ``replay`` controller: commands read from a table, held between its entries.

Entry ``j`` of ``tau_u`` and ``tau_r`` is sent at every control sample of ``[j dt, (j + 1)
dt)``; after the last entry the last is held. The state is ignored: this is an open-loop
input sequence, the form of a feasibility witness (``usvtrack feasibility`` writes one as a
scenario file, docs/feasibility.md), and of any input recorded elsewhere that a user wants to
replay through usvtrack's actuator, quantizers, link and thrusters.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.component import REGISTRIES, Controller
from ..core.jit import kernel
from ..core.params import ConfigError, Params, check_number, param
from ..core.status import D_NONE, OK

__all__ = ["ReplayParams", "Replay"]


#: an entry of the table: any finite number (the metadata :func:`check_number` reads)
_ENTRY = dict(kind=float, lo=None, hi=None, lo_open=False, hi_open=False, allow_inf=False)


def _numbers(values: tuple, path: str) -> tuple[float, ...]:
    """A table column (a list already: :class:`Params` checked it) as floats."""
    if len(values) == 0:
        raise ConfigError(path, list(values), "must be a list of at least one finite number")
    return tuple(check_number(f"{path}[{j}]", x, _ENTRY) for j, x in enumerate(values))


@dataclass(frozen=True)
class ReplayParams(Params):
    """The table: its interval and the surge force and yaw moment of each entry."""

    section = "controller"
    dt: float = param(1.0, lo=0.0, lo_open=True, unit="s",
                      doc="interval of the table: entry j is sent on [j dt, (j+1) dt)")
    tau_u: tuple = param((0.0,), kind=tuple, doc="surge force tau_u of each entry")
    tau_r: tuple = param((0.0,), kind=tuple,
                         doc="yaw moment tau_r of each entry (as many as tau_u)")

    def validate(self) -> None:
        tu = _numbers(self.tau_u, f"{self.section}.tau_u")
        tr = _numbers(self.tau_r, f"{self.section}.tau_r")
        if len(tr) != len(tu):
            raise ConfigError(f"{self.section}.tau_r", f"{len(tr)} entries",
                              f"must have as many entries as {self.section}.tau_u ({len(tu)})")
        object.__setattr__(self, "tau_u", tu)
        object.__setattr__(self, "tau_r", tr)

    def to_array(self) -> np.ndarray:
        """Kernel layout: ``tau_u`` then ``tau_r``."""
        return np.array(self.tau_u + self.tau_r, dtype=np.float64)


@kernel
def replay_init(t, eta_nu, ref, track, pm, pk):
    """No state."""
    return OK, D_NONE, ()


@kernel
def replay_step(t, Ts, eta_nu, ref, track, state, pm, pk):
    """The entry of the sample at ``t``: ``j = ⌊(t + Ts/2)/dt⌋`` (the sample's own interval,
    free of rounding at its edges), held at the last; its index is the one signal."""
    n, dt, g = pk
    j = int((t + 0.5 * Ts) / dt)
    if j > n - 1:
        j = n - 1
    return OK, D_NONE, g[j], g[n + j], (float(j),), state


class Replay(Controller):
    """An input table replayed open loop; not ended by the bound."""

    name = "replay"
    description = "commands from a table (dt, tau_u, tau_r), held; a feasibility witness"
    source = "-"
    params_class = ReplayParams
    signal_names = ("replay_entry",)
    kernels = {"init": replay_init, "step": replay_step}
    bounded = False
    command_equation = "tau = the table's entry of the sample"

    @classmethod
    def kernel_params(cls, params: ReplayParams, scenario: Any) -> tuple:
        """``(n, dt, array)`` with the array of :meth:`ReplayParams.to_array`."""
        return len(params.tau_u), float(params.dt), params.to_array()


REGISTRIES["controller"].add(Replay)
