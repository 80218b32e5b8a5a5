"""The control sample that ``vector_math.py`` and ``_vectorised_sample.py`` both time, as plain
functions: each script compiles them with its own options (the second inlines them, after
rebinding the kernels' math to :mod:`usvtrack.core.vmath`); and the timer both use."""

from __future__ import annotations

import math
import time

from usvtrack.sim import loop as L


def best(f, *args, reps: int = 7) -> float:
    """The shortest of ``reps`` timed calls of ``f(*args)``, after one untimed (warm) call."""
    f(*args)
    shortest = math.inf
    for _ in range(reps):
        t0 = time.perf_counter()
        f(*args)
        shortest = min(shortest, time.perf_counter() - t0)
    return shortest


def first(a):
    """The carried state ``(xs, cs)`` at t = 0 of the case whose kernel arguments are ``a``
    (a :class:`usvtrack.sim.simulate.Case`)."""
    xs = L.initial_state(a.eta_nu0, a.parts.reference)
    ref, eta_nu, track = L._measure(0.0, xs, a.parts.reference, a.pf)
    _status, _detail, cs = L.controller_init(0.0, eta_nu, ref, track, a.pm, a.parts.controller)
    return (xs, cs)


def sample(k, Ts, carry, a):
    """A control sample of the package's own kernels (the paper's law, its disturbance and the
    RK4 step; quantizers, link and book-keeping left out)."""
    xs, cs = carry
    t = k * Ts
    ref, eta_nu, track = L._measure(t, xs, a.parts.reference, a.pf)
    _st, _det, tau_u, tau_r, _sig, cs_next = L.controller_step(t, Ts, eta_nu, ref, track, cs,
                                                               a.pm, a.parts.controller)
    w = L.disturbance_stages(t, Ts, (), a.parts.disturbance)
    return (L.rk4_step(t, Ts, xs, (tau_u, 0.0, tau_r), w, a.parts.vessel, a.parts.reference),
            cs_next)


def one_by_one(first_c, sample_c):
    """``B`` vehicles one after another, ``N`` samples each, with the compiled ``first_c`` and
    ``sample_c``; ``out[i]`` receives vehicle ``i``'s final x."""
    def run(B, N, Ts, a, out):
        for i in range(B):
            c = first_c(a)
            for k in range(N):
                c = sample_c(k, Ts, c, a)
            out[i] = c[0][0]

    return run
