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
 I_TRANS_R, I_FINAL_RE) = range(11)
N_INFO = 11
RMS_WINDOW = 50.0  # seconds: rms_R_e_last_50s is taken over the last 50 s of the horizon


@kernel
def _vessel_and_target(xs, c, s, Qu, Qr, w, g, pv, out):
    """Stack the vessel's derivative (heading as ``c = cos ψ``, ``s = sin ψ``) under forces
    ``Q + τ_w`` and the target's derivative ``g``."""
    d = vessel_rhs_cs(c, s, xs[3], xs[4], xs[5], Qu + w[0], w[1], Qr + w[2], pv)
    for i in range(6):
        out[i] = d[i]
    out[6] = g[0]
    out[7] = g[1]
    out[8] = g[2]


@kernel
def plant_rhs(t, xs, Qu, Qr, pv, pt, pd, out):
    """Vessel (1)–(2) driven by the held commands plus disturbance (73), and target (9)."""
    _vessel_and_target(xs, math.cos(xs[2]), math.sin(xs[2]), Qu, Qr, disturbance_forces(t, pd),
                       target_rhs(xs[8], pt), pv, out)


@kernel
def rk4_step(t, h, xs, Qu, Qr, pv, pt, pd, k1, k2, k3, k4, tmp):
    """Classical RK4 of :func:`plant_rhs` over ``[t, t + h]`` in place on ``xs``, commands held
    (zero-order hold).

    Two exact economies: the disturbance depends on ``t`` alone and the target's derivative on
    ``ψ_d`` alone with ``ψ̇_d = R_d`` constant, so stages 2 and 3 share them; and every stage's
    sines and cosines are those of the step's start rotated by the stage increment
    (:func:`usvtrack._trig.rotate`).
    """
    n = xs.shape[0]
    om = pd[OMEGA]
    ct, st = math.cos(om * t), math.sin(om * t)
    cd, sd = math.cos(xs[8]), math.sin(xs[8])
    c1, s1 = math.cos(xs[2]), math.sin(xs[2])
    R_d = pt[R_D]

    _vessel_and_target(xs, c1, s1, Qu, Qr, disturbance_forces_cs(ct, st, pd),
                       target_rhs_cs(cd, sd, pt), pv, k1)
    for i in range(n):
        tmp[i] = xs[i] + 0.5 * h * k1[i]
    cm, sm = rotate(ct, st, 0.5 * h * om)
    w_mid = disturbance_forces_cs(cm, sm, pd)
    cm, sm = rotate(cd, sd, 0.5 * h * R_d)
    g_mid = target_rhs_cs(cm, sm, pt)
    c, s = rotate(c1, s1, 0.5 * h * k1[2])
    _vessel_and_target(tmp, c, s, Qu, Qr, w_mid, g_mid, pv, k2)
    for i in range(n):
        tmp[i] = xs[i] + 0.5 * h * k2[i]
    c, s = rotate(c1, s1, 0.5 * h * k2[2])
    _vessel_and_target(tmp, c, s, Qu, Qr, w_mid, g_mid, pv, k3)
    for i in range(n):
        tmp[i] = xs[i] + h * k3[i]
    ce, se = rotate(ct, st, h * om)
    w_end = disturbance_forces_cs(ce, se, pd)
    ce, se = rotate(cd, sd, h * R_d)
    g_end = target_rhs_cs(ce, se, pt)
    c, s = rotate(c1, s1, h * k3[2])
    _vessel_and_target(tmp, c, s, Qu, Qr, w_end, g_end, pv, k4)
    for i in range(n):
        xs[i] = xs[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@kernel
def run_kernel(xs0, pv, pt, pd, pf, pc, centres, inv2s2, lattice, pqu, pqr, Ts, N, log_every,
               k_win,
               bound, rec, last_sig, info):
    """The closed loop over samples 0 … N. Fills ``rec`` (rows of :data:`COLUMNS`, every
    ``log_every``-th sample), ``last_sig`` (signals at the last sample reached) and ``info``."""
    xs = xs0.copy()
    cs = np.empty(C.N_STATE)
    cs_next = np.empty(C.N_STATE)
    sig = np.full(C.N_SIGNALS, np.nan)
    k1 = np.empty(N_X)
    k2 = np.empty(N_X)
    k3 = np.empty(N_X)
    k4 = np.empty(N_X)
    tmp = np.empty(N_X)
    status, detail = paper_init(0.0, xs, pc, pv, pt, pf, cs)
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
    t_end = 0.0
    for k in range(N + 1):
        t = k * Ts
        t_end = t
        st, det, tau_u, tau_r = paper_step(t, Ts, xs, cs, pc, pv, pt, pf, centres, inv2s2,
                                           lattice, sig, cs_next)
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
        Qu, qs_u = quantizer_step(tau_u, qs_u, pqu)
        Qr, qs_r = quantizer_step(tau_r, qs_r, pqr)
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
        if k % log_every == 0:
            row = rec[rows]
            row[0] = t
            for i in range(N_X):
                row[_OFF_STATE + i] = xs[i]
            for i in range(C.N_SIGNALS):
                row[_OFF_SIG + i] = sig[i]
            for i in range(C.N_STATE):
                row[_OFF_CS + i] = cs[i]
            wu, wv, wr = disturbance_forces(t, pd)
            row[_OFF_Q] = Qu
            row[_OFF_Q + 1] = Qr
            row[_OFF_Q + 2] = wu
            row[_OFF_Q + 3] = wv
            row[_OFF_Q + 4] = wr
            rows += 1
        if k == N:
            break
        rk4_step(t, Ts, xs, Qu, Qr, pv, pt, pd, k1, k2, k3, k4, tmp)
        finite = True
        for i in range(N_X):
            if not math.isfinite(xs[i]):
                finite = False
        if not finite:
            status = C.DIVERGED
            detail = C.D_STATE
            t_end = t + Ts
            break
        if abs(xs[3]) > bound or abs(xs[4]) > bound or abs(xs[5]) > bound:
            status = C.DIVERGED
            detail = C.D_BOUND
            t_end = t + Ts
            break
        for i in range(C.N_STATE):
            if not math.isfinite(cs_next[i]):
                finite = False
        if not finite:
            status = C.DIVERGED
            detail = C.D_EST
            t_end = t + Ts
            break
        for i in range(C.N_STATE):
            cs[i] = cs_next[i]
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
    return rows


class KernelArgs(NamedTuple):
    """A scenario as the arrays and scalars of :func:`run_kernel`, in its argument order."""

    xs0: np.ndarray
    pv: tuple
    pt: tuple
    pd: tuple
    pf: tuple
    pc: tuple
    centres: np.ndarray
    inv2s2: np.ndarray
    lattice: np.ndarray
    pqu: tuple
    pqr: tuple
    Ts: float
    N: int
    log_every: int
    k_win: int
    bound: float


def kernel_args(s: Scenario) -> KernelArgs:
    """The scenario in kernel form."""
    i = s.initial
    xs0 = np.array([i.x, i.y, i.psi, i.u, i.v, i.r, s.target.x_d0, s.target.y_d0,
                    s.target.psi_d0], dtype=np.float64)
    sim = s.simulation
    N = sim.n_steps
    k_win = max(0, N - int(round(RMS_WINDOW / sim.Ts)))
    return KernelArgs(xs0, s.vessel.kernel_params(), s.target.kernel_params(),
                      s.disturbance.kernel_params(), s.performance.kernel_params(),
                      s.controller.kernel_params(), s.rbf.centre_array, s.rbf.inv_two_sigma2,
                      s.rbf.lattice, s.quantizer_u.kernel_params(),
                      s.quantizer_r.kernel_params(), float(sim.Ts), int(N), int(sim.log_every),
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
