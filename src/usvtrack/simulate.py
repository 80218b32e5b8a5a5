"""Sampled-data closed loop (SPEC.md §9) — the one place where integration happens.

At every control sample ``t_k = k Ts`` (k = 0 … N, N = round(T/Ts)) the controller computes
``(τ_u, τ_r)`` from the measured state, the quantizers turn them into ``(Q(τ_u), Q(τ_r))``, and the
vessel and the target advance over ``[t_k, t_k + Ts]`` by one classical RK4 step with the quantized
commands held (zero-order hold) and the disturbance (73) evaluated at the stage times.

The whole loop is compiled (numba, cached on disk). A run that meets numerical trouble — the
prescribed bound reached (``R_n ≥ 1``, (16)–(17)), a singular command (``cos ψ_e → 0`` in (22)),
a non-finite or runaway value — stops at that sample with a status and a diagnosis; everything
recorded before it is kept.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from . import controllers as C
from ._jit import kernel
from ._trig import rotate
from .actuator import TAU_R_MAX, TAU_U_MAX, saturate
from .config import Scenario
from .controllers import paper_init, paper_step
from .disturbance import OMEGA, disturbance_forces, disturbance_forces_cs
from .quantizer import quantizer_init, quantizer_step
from .reference import R_D, target_rhs, target_rhs_cs
from .result import Result
from .vessel import vessel_rhs_cs

__all__ = ["simulate", "rk4_step", "plant_rhs", "COLUMNS", "STATE_COLUMNS"]

STATE_COLUMNS = ("x", "y", "psi", "u", "v", "r", "x_d", "y_d", "psi_d")
N_X = len(STATE_COLUMNS)
#: recorded signals, in the order of the columns of the record
COLUMNS = (("t",) + STATE_COLUMNS + C.SIGNAL_NAMES + C.STATE_NAMES
           + ("Q_tau_u", "Q_tau_r", "tau_wu", "tau_wv", "tau_wr"))
_OFF_STATE = 1
_OFF_SIG = _OFF_STATE + N_X
_OFF_CS = _OFF_SIG + C.N_SIGNALS
_OFF_Q = _OFF_CS + C.N_STATE
N_COLUMNS = len(COLUMNS)

# info vector returned by the kernel
(I_STATUS, I_DETAIL, I_SAMPLES, I_ROWS, I_T_END, I_MAX_RN, I_SUMSQ, I_NWIN, I_TRANS_U,
 I_TRANS_R, I_FINAL_RE, I_EFFORT_U, I_EFFORT_R, I_SAT_U, I_SAT_R) = range(15)
N_INFO = 15
RMS_WINDOW = 50.0  # seconds: rms_R_e_last_50s is taken over the last 50 s of the horizon


@kernel
def _vessel_and_target(xs, c, s, Qu, Qr, w, g, pv):
    """The vessel's derivative (heading given as ``c = cos ψ``, ``s = sin ψ``) under forces
    ``Q + τ_w``, followed by the target's derivative ``g``: a 9-tuple."""
    d = vessel_rhs_cs(c, s, xs[3], xs[4], xs[5], Qu + w[0], w[1], Qr + w[2], pv)
    return (d[0], d[1], d[2], d[3], d[4], d[5], g[0], g[1], g[2])


@kernel
def _axpy(x, a, k):
    """``x + a·k`` for 9-tuples."""
    return (x[0] + a * k[0], x[1] + a * k[1], x[2] + a * k[2], x[3] + a * k[3], x[4] + a * k[4],
            x[5] + a * k[5], x[6] + a * k[6], x[7] + a * k[7], x[8] + a * k[8])


@kernel
def plant_rhs(t, xs, Qu, Qr, pv, pt, pd):
    """Vessel (1)–(2) driven by the held commands plus disturbance (73), and target (9).

    ``xs = (x, y, ψ, u, v, r, x_d, y_d, ψ_d)``; returns its derivative as a 9-tuple.
    """
    return _vessel_and_target(xs, math.cos(xs[2]), math.sin(xs[2]), Qu, Qr,
                              disturbance_forces(t, pd), target_rhs(xs[8], pt), pv)


@kernel
def rk4_step(t, h, xs, Qu, Qr, pv, pt, pd):
    """Classical RK4 of :func:`plant_rhs` over ``[t, t + h]``, commands held (zero-order hold).

    Returns the state at ``t + h``. Two exact economies: the disturbance depends on ``t`` alone
    and the target's derivative on ``ψ_d`` alone with ``ψ̇_d = R_d`` constant, so stages 2 and 3
    share them; and every stage's sines and cosines are those of the step's start rotated by the
    stage increment (:func:`usvtrack._trig.rotate`).
    """
    om = pd[OMEGA]
    ct, st = math.cos(om * t), math.sin(om * t)
    cd, sd = math.cos(xs[8]), math.sin(xs[8])
    c1, s1 = math.cos(xs[2]), math.sin(xs[2])
    R_d = pt[R_D]

    k1 = _vessel_and_target(xs, c1, s1, Qu, Qr, disturbance_forces_cs(ct, st, pd),
                            target_rhs_cs(cd, sd, pt), pv)
    cm, sm = rotate(ct, st, 0.5 * h * om)
    w_mid = disturbance_forces_cs(cm, sm, pd)
    cm, sm = rotate(cd, sd, 0.5 * h * R_d)
    g_mid = target_rhs_cs(cm, sm, pt)
    c, s = rotate(c1, s1, 0.5 * h * k1[2])
    k2 = _vessel_and_target(_axpy(xs, 0.5 * h, k1), c, s, Qu, Qr, w_mid, g_mid, pv)
    c, s = rotate(c1, s1, 0.5 * h * k2[2])
    k3 = _vessel_and_target(_axpy(xs, 0.5 * h, k2), c, s, Qu, Qr, w_mid, g_mid, pv)
    ce, se = rotate(ct, st, h * om)
    w_end = disturbance_forces_cs(ce, se, pd)
    ce, se = rotate(cd, sd, h * R_d)
    g_end = target_rhs_cs(ce, se, pt)
    c, s = rotate(c1, s1, h * k3[2])
    k4 = _vessel_and_target(_axpy(xs, h, k3), c, s, Qu, Qr, w_end, g_end, pv)
    h6 = h / 6.0
    return (xs[0] + h6 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
            xs[1] + h6 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
            xs[2] + h6 * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]),
            xs[3] + h6 * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3]),
            xs[4] + h6 * (k1[4] + 2.0 * k2[4] + 2.0 * k3[4] + k4[4]),
            xs[5] + h6 * (k1[5] + 2.0 * k2[5] + 2.0 * k3[5] + k4[5]),
            xs[6] + h6 * (k1[6] + 2.0 * k2[6] + 2.0 * k3[6] + k4[6]),
            xs[7] + h6 * (k1[7] + 2.0 * k2[7] + 2.0 * k3[7] + k4[7]),
            xs[8] + h6 * (k1[8] + 2.0 * k2[8] + 2.0 * k3[8] + k4[8]))


@kernel
def _all_finite(x):
    ok = True
    for v in x:
        ok = ok and math.isfinite(v)
    return ok


@kernel
def run_kernel(xs0, pv, pt, pd, pf, pc, prbf, pqu, pqr, pa, Ts, N, log_every, k_win, bound,
               rec, last_sig, info):
    """The closed loop over samples 0 … N. Fills ``rec`` (rows of :data:`COLUMNS`, every
    ``log_every``-th sample), ``last_sig`` (signals at the last sample reached) and ``info``."""
    xs = xs0
    status, detail, cs = paper_init(0.0, xs, pc, pv, pt, pf)
    sig = C.NAN_SIGNALS
    qs_u = quantizer_init(pqu)
    qs_r = quantizer_init(pqr)
    Qu_prev = 0.0
    Qr_prev = 0.0
    max_rn = 0.0
    sumsq = 0.0
    nwin = 0
    trans_u = 0
    trans_r = 0
    rows = 0
    samples = 0
    final_re = math.nan
    effort_u = 0.0
    effort_r = 0.0
    sat_u = 0
    sat_r = 0
    t_end = 0.0
    for k in range(N + 1):
        t = k * Ts
        t_end = t
        st, det, tau_u, tau_r, sig, cs_next = paper_step(t, Ts, xs, cs, pc, pv, pt, pf, prbf)
        rn = sig[C.S_RN]
        if rn > max_rn:
            max_rn = rn
        if st != C.OK:
            status = st
            detail = det
            break
        if not (math.isfinite(tau_u) and math.isfinite(tau_r)):
            status = C.DIVERGED
            detail = C.D_TAU
            break
        if abs(tau_u) > bound or abs(tau_r) > bound:
            status = C.DIVERGED
            detail = C.D_BOUND
            break
        tu, su = saturate(tau_u, pa[TAU_U_MAX])
        tr, sr = saturate(tau_r, pa[TAU_R_MAX])
        sat_u += su
        sat_r += sr
        Qu, qs_u = quantizer_step(tu, qs_u, pqu)
        Qr, qs_r = quantizer_step(tr, qs_r, pqr)
        if Qu != Qu_prev:
            trans_u += 1
        if Qr != Qr_prev:
            trans_r += 1
        Qu_prev = Qu
        Qr_prev = Qr
        if k >= k_win:
            sumsq += sig[C.S_RE] * sig[C.S_RE]
            nwin += 1
        samples = k + 1
        final_re = sig[C.S_RE]
        if k < N:  # the command is held over [t_k, t_k + Ts]
            effort_u += Qu * Qu * Ts
            effort_r += Qr * Qr * Ts
        if k % log_every == 0:
            rec[rows, 0] = t
            for i in range(N_X):
                rec[rows, _OFF_STATE + i] = xs[i]
            for i in range(C.N_SIGNALS):
                rec[rows, _OFF_SIG + i] = sig[i]
            for i in range(C.N_STATE):
                rec[rows, _OFF_CS + i] = cs[i]
            wu, wv, wr = disturbance_forces(t, pd)
            rec[rows, _OFF_Q] = Qu
            rec[rows, _OFF_Q + 1] = Qr
            rec[rows, _OFF_Q + 2] = wu
            rec[rows, _OFF_Q + 3] = wv
            rec[rows, _OFF_Q + 4] = wr
            rows += 1
        if k == N:
            break
        xs = rk4_step(t, Ts, xs, Qu, Qr, pv, pt, pd)
        if not _all_finite(xs):
            status = C.DIVERGED
            detail = C.D_STATE
            t_end = t + Ts
            break
        if abs(xs[3]) > bound or abs(xs[4]) > bound or abs(xs[5]) > bound:
            status = C.DIVERGED
            detail = C.D_BOUND
            t_end = t + Ts
            break
        if not _all_finite(cs_next):
            status = C.DIVERGED
            detail = C.D_EST
            t_end = t + Ts
            break
        cs = cs_next
    for i in range(C.N_SIGNALS):
        last_sig[i] = sig[i]
    info[I_STATUS] = status
    info[I_DETAIL] = detail
    info[I_SAMPLES] = samples
    info[I_ROWS] = rows
    info[I_T_END] = t_end
    info[I_MAX_RN] = max_rn
    info[I_SUMSQ] = sumsq
    info[I_NWIN] = nwin
    info[I_TRANS_U] = trans_u
    info[I_TRANS_R] = trans_r
    info[I_FINAL_RE] = final_re
    info[I_EFFORT_U] = effort_u
    info[I_EFFORT_R] = effort_r
    info[I_SAT_U] = sat_u
    info[I_SAT_R] = sat_r
    return rows


class KernelArgs(NamedTuple):
    """A scenario as the arrays and scalars of :func:`run_kernel`, in its argument order."""

    xs0: tuple
    pv: tuple
    pt: tuple
    pd: tuple
    pf: tuple
    pc: tuple
    prbf: tuple
    pqu: tuple
    pqr: tuple
    pa: tuple
    Ts: float
    N: int
    log_every: int
    k_win: int
    bound: float


def kernel_args(s: Scenario) -> KernelArgs:
    """The scenario in kernel form."""
    i = s.initial
    xs0 = tuple(float(v) for v in (i.x, i.y, i.psi, i.u, i.v, i.r, s.target.x_d0,
                                   s.target.y_d0, s.target.psi_d0))
    sim = s.simulation
    N = sim.n_steps
    k_win = max(0, N - int(round(RMS_WINDOW / sim.Ts)))
    return KernelArgs(xs0, s.vessel.kernel_params(), s.target.kernel_params(),
                      s.disturbance.kernel_params(), s.performance.kernel_params(),
                      s.controller.kernel_params(), s.rbf.kernel_params(),
                      s.quantizer_u.kernel_params(),
                      s.quantizer_r.kernel_params(), s.actuator.kernel_params(),
                      float(sim.Ts), int(N), int(sim.log_every),
                      int(k_win), float(sim.divergence_bound))


def simulate(config: Scenario | str, *, log_every: int | None = None) -> Result:
    """Run one scenario.

    Parameters
    ----------
    config : Scenario or str
        A scenario, a preset name (``"paper-II"``) or the path of a TOML file.
    log_every : int, optional
        Record every N-th control sample (overrides ``simulation.log_every``). Summary metrics
        always use every sample.

    Returns
    -------
    Result
        Named signals, status (``ok``, ``pp_violated``, ``singular``, ``diverged``), diagnosis and
        summary. A failed run keeps everything recorded up to the failing sample.
    """
    if not isinstance(config, Scenario):
        from .config import load_config

        config = load_config(config)
    if log_every is not None:
        config = config.replace(simulation=config.simulation.replace(log_every=int(log_every)))
    args = kernel_args(config)
    rec = np.empty((args.N // args.log_every + 1, N_COLUMNS))
    last_sig = np.full(C.N_SIGNALS, np.nan)
    info = np.zeros(N_INFO)
    rows = run_kernel(*args, rec, last_sig, info)
    return Result.from_kernel(config, rec[:rows], COLUMNS, info, last_sig)
