"""A case's kernel arguments as one row of numbers, so that many cases travel as one array.

:func:`case_args` is the tuple a case hands to the compiled loop
(:func:`usvtrack.sim.loop.run_loop`'s per-case arguments, divergence bound and stop flag
included). :func:`flatten` lists its numbers depth first — floats as they are, integers and
booleans as floats (exact: they are small) — and skips arrays, which every case of one group
shares with the group's prototype. In compiled code :func:`usvtrack.core.jit.unflatten` rebuilds
the tuple from a row, with the very types of the prototype, so the loop compiled for a single
run is the loop that runs each row: the same function on the same values, hence the same bits.

Cases are grouped by :func:`group_key`: the same loop (combination of components), the same
numba type of the arguments and the same contents of their arrays.
"""

from __future__ import annotations

import hashlib
from typing import Any

import numpy as np

from .simulate import KernelArgs, kernel_args

__all__ = ["case_args", "flatten", "group_key", "PER_CASE"]

#: the fields of :class:`~usvtrack.sim.simulate.KernelArgs` that may differ between the cases of
#: one compiled call, in the order of :func:`case_args`
PER_CASE = ("eta_nu0", "pv", "pr", "pd", "pa", "pqu", "pqr", "pl", "pt", "pc", "pm", "pf",
            "bound", "stop_at_bound")


def case_args(args: KernelArgs) -> tuple:
    """The per-case part of a scenario's kernel arguments (layout :data:`PER_CASE`)."""
    return tuple(getattr(args, name) for name in PER_CASE)


def flatten(value: Any) -> list[float]:
    """The numbers of a nested tuple, depth first, as floats; arrays are skipped."""
    out: list[float] = []

    def walk(x: Any) -> None:
        if isinstance(x, tuple):
            for y in x:
                walk(y)
        elif isinstance(x, (bool, int, float, np.bool_, np.integer, np.floating)):
            out.append(float(x))

    walk(value)
    return out


def _arrays(value: Any, out: list[np.ndarray]) -> list[np.ndarray]:
    if isinstance(value, tuple):
        for y in value:
            _arrays(y, out)
    elif isinstance(value, np.ndarray):
        out.append(value)
    return out


def group_key(scenario: Any, args: tuple) -> tuple:
    """Cases with equal keys run in one compiled call: the component classes, the numba type
    of ``args`` (from :func:`case_args`) and a digest of the arrays inside it."""
    import numba

    h = hashlib.sha256()
    for a in _arrays(args, []):
        h.update(str((a.dtype, a.shape)).encode())
        h.update(np.ascontiguousarray(a).tobytes())
    slots = ("vessel", "reference", "disturbance", "actuator", "quantizer_u", "quantizer_r",
             "link", "thruster", "controller")
    return (tuple(scenario.component(s) for s in slots), str(numba.typeof(args)), h.hexdigest())


def scenario_row(scenario: Any) -> tuple[tuple, list[float]]:
    """``(per-case arguments, their row)`` of one scenario."""
    args = case_args(kernel_args(scenario))
    return args, flatten(args)
