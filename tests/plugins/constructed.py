"""Test-only controllers that construct the cases the diagnoses must recognise."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

import usvtrack
from usvtrack import Controller, Params, kernel, param

OK = int(usvtrack.Status.OK)


@dataclass(frozen=True)
class ChatterParams(Params):
    """tau = a0 exp(rate t) (-1)^k on both channels (k the sample index); alternate = 0 keeps the
    sign."""

    section = "controller"
    a0: float = param(0.01)
    rate: float = param(0.0)
    alternate: float = param(1.0)

    def to_array(self) -> np.ndarray:
        return np.array([self.a0, self.rate, self.alternate])


@kernel
def chatter_init(t, eta_nu, ref, track, pm, pk):
    return OK, 0, ()


@kernel
def chatter_step(t, Ts, eta_nu, ref, track, state, pm, pk):
    a0, rate, alternate = pk
    k = int(round(t / Ts))
    sign = -1.0 if (alternate != 0.0 and k % 2 == 1) else 1.0
    tau = sign * a0 * math.exp(rate * t)
    return OK, 0, tau, 0.1 * tau, (), state


class Chatter(Controller):
    """Sample-rate sign switching with a prescribed amplitude."""

    name = "chatter"
    description = "test: alternating commands"
    source = "tests"
    params_class = ChatterParams
    kernels = {"init": chatter_init, "step": chatter_step}
    bounded = False


@dataclass(frozen=True)
class KickParams(Params):
    """A surge force ``kick`` from ``t_kick`` on, nothing before."""

    section = "controller"
    kick: float = param(1e7)
    t_kick: float = param(1.0)

    def to_array(self) -> np.ndarray:
        return np.array([self.kick, self.t_kick])


@kernel
def kick_init(t, eta_nu, ref, track, pm, pk):
    return OK, 0, ()


@kernel
def kick_step(t, Ts, eta_nu, ref, track, state, pm, pk):
    tau = pk[0] if t >= pk[1] else 0.0
    return OK, 0, tau, 0.0, (), state


class Kick(Controller):
    """One enormous surge force: the state blows up within a sample."""

    name = "kick"
    description = "test: a sudden enormous surge force"
    source = "tests"
    params_class = KickParams
    kernels = {"init": kick_init, "step": kick_step}
    #: stopped at the bound, as a law that enforces it: the tests judge how it crosses
    bounded = True
