"""The uniform quantizer: ``Q(τ) = Δ · round(τ/Δ)``, the textbook mid-tread quantizer, beside the
logarithmic ones (Liberzon, *Switching in Systems and Control*, 2003, §5.3)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.component import Quantizer
from ..core.jit import kernel
from ..core.params import Params, param

__all__ = ["UniformParams", "UniformQuantizer"]


@dataclass(frozen=True)
class UniformParams(Params):
    """Step Δ of the uniform quantizer (the error is at most Δ/2)."""

    section = "quantizer"
    step: float = param(0.01, lo=0.0, lo_open=True, doc="quantization step Delta")

    def to_array(self) -> np.ndarray:
        return np.array([self.step], dtype=np.float64)


@kernel
def uniform_init(p):
    """No memory (the state tuple holds the last output, for symmetry with the others)."""
    return (0.0,)


@kernel
def uniform_step(tau, state, p):
    """``Δ · round(τ/Δ)`` (halves away from zero)."""
    q = p[0] * math.copysign(math.floor(abs(tau) / p[0] + 0.5), tau)
    return q, (q,)


class UniformQuantizer(Quantizer):
    """Mid-tread uniform quantizer."""

    name = "uniform"
    description = "uniform (mid-tread) quantizer Q = step * round(tau/step)"
    source = "Liberzon 2003, Switching in Systems and Control, sec. 5.3"
    params_class = UniformParams
    kernels = {"init": uniform_init, "step": uniform_step}
