"""A case's kernel arguments as one row of numbers, so that many cases travel as one array.

:func:`case_args` is the tuple a case hands to the compiled loop
(:func:`usvtrack.sim.loop.run_loop`'s per-case arguments, divergence bound and stop flag
included). :func:`flatten` lists its numbers depth first — floats as they are, integers and
booleans as floats (exact: they are small) — and skips arrays, which every case of one group
shares with the group's prototype. In compiled code :func:`usvtrack.core.jit.unflatten` rebuilds
the tuple from a row, with the very types of the prototype, so the loop compiled for a single
run is the loop that runs each row: the same function on the same values, hence the same bits.

Cases are grouped by the key of :func:`scenario_group`: the same loop (combination of
components), the same nesting and number types of the arguments (hence the same numba types)
and the same contents of their arrays.
"""

from __future__ import annotations

import hashlib
from typing import Any

import numpy as np

from ..core.component import SLOTS
from .simulate import Case, KernelArgs, kernel_args

__all__ = ["case_args", "flatten", "scenario_row", "scenario_group"]


def case_args(args: KernelArgs) -> Case:
    """The per-case part of a scenario's kernel arguments (:class:`~usvtrack.sim.simulate.Case`:
    its numbers, depth first, are a batch's row)."""
    return args.case


def flatten(value: Any) -> list[float]:
    """The numbers of a nested tuple, depth first, as floats; arrays are skipped."""
    return _walk(value, [], None)


def _walk(x: Any, out: list[float], shape: list | None) -> list[float]:
    """Append the numbers of ``x`` to ``out`` (depth first, as floats) and, if ``shape`` is a
    list, a token per node to it: the structure that decides the compiled types."""
    if isinstance(x, tuple):
        if shape is not None:
            shape.append(len(x))
        for y in x:
            _walk(y, out, shape)
    elif isinstance(x, np.ndarray):
        if shape is not None:  # the group shares the array: its type and contents
            shape.append((x.dtype.str, x.shape, x.flags.c_contiguous, x.flags.f_contiguous,
                          x.flags.writeable,
                          hashlib.sha1(np.ascontiguousarray(x).tobytes()).hexdigest()))
    else:
        if shape is not None:
            shape.append(type(x))  # float, int, bool or a numpy scalar type: its own numba type
        out.append(float(x))
    return out


def scenario_row(scenario: Any) -> tuple[tuple, list[float]]:
    """``(per-case arguments, their row)`` of one scenario."""
    args = case_args(kernel_args(scenario))
    return args, flatten(args)


def scenario_group(scenario: Any) -> tuple[tuple, tuple, list[float]]:
    """``(per-case arguments, group key, row)`` of one scenario, in one walk of the arguments.

    Cases with equal keys run in one compiled call: the key holds the component classes and
    the shape of the arguments — their nesting, the type of each number, and the type and
    contents of each array — what decides the compiled types and what the cases share."""
    args = case_args(kernel_args(scenario))
    shape: list = []
    row = _walk(args, [], shape)
    return args, (tuple(scenario.component(s.attr) for s in SLOTS), tuple(shape)), row
