"""The sampled-data closed loop (docs/equations.md §9), written once for every combination.

At every control sample ``t_k = k Ts`` (k = 0 … N, N = round(T/Ts)) the reference gives η_d and
its rates, the controller computes ``(τ_u, τ_r)`` from the measured state, the actuator and the
quantizers turn them into ``(Q(τ_u), Q(τ_r))``, the link carries them to the thrusters, the
thrusters turn what arrives into the applied forces ``(X, Y, N)``, and the vessel and the
reference's state advance over ``[t_k, t_k + Ts]`` by one classical RK4 step with the forces
held (zero-order hold) and the disturbance evaluated at the stage times. This is the one place
where integration happens.

The names between the ``<components>`` markers are the kernels the loop calls. This file binds
the paper's; :mod:`usvtrack.sim.compose` writes a copy of it with the chosen components' kernels
bound there instead, compiled and cached on disk per combination. A run that meets numerical
trouble — the prescribed bound reached, a singular command, a non-finite or runaway value —
stops at that sample with a status and a diagnosis; everything recorded before it is kept.
"""

from __future__ import annotations

import math

import numpy as np

from usvtrack.control.funnel import B_INF, performance_bound
from usvtrack.control.paper import paper_init, paper_step
from usvtrack.control.quantizer import quantizer_init, quantizer_step
from usvtrack.core import vmath
from usvtrack.core.jit import all_finite, current_of, kernel, store, unflatten
from usvtrack.core.status import (
    D_BOUND,
    D_COMMAND,
    D_EST,
    D_JUMP,
    D_NONE,
    D_RN,
    D_SATURATED,
    D_STATE,
    D_TAU,
    DIVERGED,
    INFEASIBLE,
    JUMP_RN,
    JUMP_SPEED_FACTOR,
    OK,
    PP_VIOLATED,
    RN_NEAR,
    SAT_WINDOW,
)
from usvtrack.core.trig import rotate
from usvtrack.models.actuator import saturation_step
from usvtrack.models.disturbance import keep_state, no_state, sinusoid_stages
from usvtrack.models.link import ideal_step
from usvtrack.models.reference import position_error, target_init, target_output, target_rhs
from usvtrack.models.thrusters import ideal_thruster_step
from usvtrack.models.vessel import paper_rhs
from usvtrack.sim.layout import (
    I_APPLIED_R,
    I_APPLIED_U,
    I_CMD_R,
    I_CMD_U,
    I_DETAIL,
    I_EFFORT_R,
    I_EFFORT_U,
    I_FINAL_RE,
    I_IAE,
    I_ITAE,
    I_LAST_OUT,
    I_MAX_RN,
    I_NWIN,
    I_REF_SPEED,
    I_RN_PREV,
    I_ROWS,
    I_SAMPLES,
    I_SAT_R,
    I_SAT_STREAK,
    I_SAT_U,
    I_SPEED,
    I_STATUS,
    I_SUMSQ,
    I_T_END,
    I_TRANS_R,
    I_TRANS_U,
    I_TV_R,
    I_TV_U,
    N_WINDOWS,
)

# <components>
vessel_rhs = paper_rhs
reference_init = target_init
reference_rhs = target_rhs
reference_output = target_output
disturbance_init = no_state
disturbance_update = keep_state
disturbance_stages = sinusoid_stages
actuator_init = no_state
actuator_step = saturation_step
quantizer_u_init = quantizer_init
quantizer_u_step = quantizer_step
quantizer_r_init = quantizer_init
quantizer_r_step = quantizer_step
link_init = no_state
link_step = ideal_step
thruster_init = no_state
thruster_step = ideal_thruster_step
controller_init = paper_init
controller_step = paper_step
# </components>


@kernel
def _stage(t, xs, c, s, c_d, s_d, tau, w, pv, pr):
    """Derivative of the integrated state ``xs = (x, y, ψ, u, v, r, η_d)``: the vessel under the
    held forces ``tau = (X, Y, N)`` plus the disturbance's forces and current ``w``, then the
    reference's ``η̇_d``. ``c, s`` and ``c_d, s_d`` are the cosines and sines of ψ and of
    ``η_d[2]``."""
    d = vessel_rhs(c, s, (xs[3], xs[4], xs[5]), (tau[0] + w[0], tau[1] + w[1], tau[2] + w[2]),
                   current_of(w), pv)
    g = reference_rhs(t, c_d, s_d, (xs[6], xs[7], xs[8]), pr)
    return (d[0], d[1], d[2], d[3], d[4], d[5], g[0], g[1], g[2])


@kernel
def _axpy(x, a, k):
    """``x + a·k`` for 9-tuples."""
    return (x[0] + a * k[0], x[1] + a * k[1], x[2] + a * k[2], x[3] + a * k[3], x[4] + a * k[4],
            x[5] + a * k[5], x[6] + a * k[6], x[7] + a * k[7], x[8] + a * k[8])


@kernel
def rk4_step(t, h, xs, tau, w, pv, pr):
    """Classical RK4 over ``[t, t + h]``, forces held (zero-order hold); returns the state at
    ``t + h``. ``w`` holds the disturbance at ``t``, ``t + h/2`` and ``t + h``.

    Every stage's sines and cosines of the two headings are those of the step's start rotated
    by the stage increment (:func:`usvtrack.core.trig.rotate`), exact to rounding.
    """
    w1, wm, we = w
    c1, s1 = math.cos(xs[2]), math.sin(xs[2])
    cd, sd = math.cos(xs[8]), math.sin(xs[8])
    k1 = _stage(t, xs, c1, s1, cd, sd, tau, w1, pv, pr)
    c, s = rotate(c1, s1, 0.5 * h * k1[2])
    c_d, s_d = rotate(cd, sd, 0.5 * h * k1[8])
    k2 = _stage(t + 0.5 * h, _axpy(xs, 0.5 * h, k1), c, s, c_d, s_d, tau, wm, pv, pr)
    c, s = rotate(c1, s1, 0.5 * h * k2[2])
    c_d, s_d = rotate(cd, sd, 0.5 * h * k2[8])
    k3 = _stage(t + 0.5 * h, _axpy(xs, 0.5 * h, k2), c, s, c_d, s_d, tau, wm, pv, pr)
    c, s = rotate(c1, s1, h * k3[2])
    c_d, s_d = rotate(cd, sd, h * k3[8])
    k4 = _stage(t + h, _axpy(xs, h, k3), c, s, c_d, s_d, tau, we, pv, pr)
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
def initial_state(eta_nu0, pr):
    """The integrated state at t = 0: the vessel's ``(η, ν)`` and the reference's ``η_d(0)``."""
    e = reference_init(pr)
    return (eta_nu0[0], eta_nu0[1], eta_nu0[2], eta_nu0[3], eta_nu0[4], eta_nu0[5],
            e[0], e[1], e[2])


@kernel
def _measure(t, xs, pr, pf):
    """At a sample: the reference output, the measured ``(η, ν)`` and ``(x_e, y_e, R_e, b1,
    ḃ1)`` of (10) and (15)."""
    ref = reference_output(t, (xs[6], xs[7], xs[8]), pr)
    x_e, y_e, R_e = position_error(xs[0], xs[1], ref[0], ref[1])
    b1, b1_dot = performance_bound(t, pf)
    return ref, (xs[0], xs[1], xs[2], xs[3], xs[4], xs[5]), (x_e, y_e, R_e, b1, b1_dot)


@kernel
def _send(tau_u, tau_r, qs_u, qs_r, Qu_prev, Qr_prev, pqu, pqr):
    """Both quantizers over one sample: ``(Q(τ_u), Q(τ_r), their states, and 1 for each
    channel whose sent value changed — a transmission)``."""
    Qu, qs_u = quantizer_u_step(tau_u, qs_u, pqu)
    Qr, qs_r = quantizer_r_step(tau_r, qs_r, pqr)
    return Qu, Qr, qs_u, qs_r, int(Qu != Qu_prev), int(Qr != Qr_prev)


@kernel
def _deliver(k, Ts, Qu, Qr, changed, ls, ts, pl, pt):
    """The link and the thrusters over one sample: ``(tau, saturated_u, saturated_r, link
    signals, thruster signals, ls, ts)`` with ``tau = (X, Y, N)`` the forces applied over it."""
    Ru, Rr, lsig, ls = link_step(k, Qu, Qr, changed, ls, pl)
    X, Y, N, su, sr, tsig, ts = thruster_step(Ts, Ru, Rr, ts, pt)
    return (X, Y, N), su, sr, lsig, tsig, ls, ts


@kernel
def _blown_up(R_n, R_n_prev, eta_nu, ref):
    """A bound crossing caused by a blow-up of the state: R_n rose by more than ``JUMP_RN`` in
    one sample while the speed exceeded ``JUMP_SPEED_FACTOR`` times the reference's."""
    speed = vmath.sqrt(eta_nu[3] * eta_nu[3] + eta_nu[4] * eta_nu[4])
    U = vmath.sqrt(ref[3] * ref[3] + ref[4] * ref[4])
    return R_n - R_n_prev > JUMP_RN and speed > JUMP_SPEED_FACTOR * max(U, 0.1)


@kernel
def _state_trouble(xs, cs_next, bound):
    """After a step: ``D_STATE`` for a non-finite plant state, ``D_BOUND`` for a velocity beyond
    ``bound``, ``D_EST`` for a non-finite controller state, else ``D_NONE``."""
    if not all_finite(xs):
        return D_STATE
    if abs(xs[3]) > bound or abs(xs[4]) > bound or abs(xs[5]) > bound:
        return D_BOUND
    if not all_finite(cs_next):
        return D_EST
    return D_NONE


@kernel
def run_loop(eta_nu0, pv, pr, pd, pa, pqu, pqr, pl, pt, pc, pm, pf, Ts, N, log_every, k_win,
             bound, stop_at_bound, rec, last_sig, info, chat):
    """The closed loop over samples 0 … N. Fills ``rec`` (rows of the layout's columns, every
    ``log_every``-th sample), ``last_sig[0]`` (the signals at the last sample reached),
    ``info`` (layout ``I_*``) and ``chat`` (the chatter accounts, ``[channel, window,
    field]``); returns the number of rows."""
    xs = initial_state(eta_nu0, pr)
    ds = disturbance_init(pd)
    acs = actuator_init(pa)
    qs_u = quantizer_u_init(pqu)
    qs_r = quantizer_r_init(pqr)
    ls = link_init(pl)
    ts = thruster_init(pt)
    ref, eta_nu, track = _measure(0.0, xs, pr, pf)
    status, detail, cs = controller_init(0.0, eta_nu, ref, track, pm, pc)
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
    R_n_prev = 0.0
    tu_prev = 0.0
    tr_prev = 0.0
    iae = 0.0
    itae = 0.0
    tv_u = 0.0
    tv_r = 0.0
    X_prev = 0.0
    N_prev = 0.0
    last_out = -1.0
    streak = 0  # consecutive samples with a force limited, up to the previous one
    sat_need = max(1, int(round(SAT_WINDOW / Ts)))
    for k in range(N + 1):
        t = k * Ts
        t_end = t
        ref, eta_nu, track = _measure(t, xs, pr, pf)
        R_e = track[2]
        b1 = track[3]
        R_n = R_e / b1  # (16)
        st, det, tau_u, tau_r, sig, cs_next = controller_step(t, Ts, eta_nu, ref, track, cs, pm,
                                                              pc)
        if R_n > max_rn:
            max_rn = R_n
        if st == OK and stop_at_bound and not R_n < 1.0:
            st = PP_VIOLATED
            det = D_RN
        if st == PP_VIOLATED and _blown_up(R_n, R_n_prev, eta_nu, ref):
            st = DIVERGED  # the crossing is the consequence of a blow-up
            det = D_JUMP
        elif st == PP_VIOLATED and streak >= sat_need:
            st = INFEASIBLE  # the bound lost with the forces at their limits
            det = D_SATURATED
        if st != OK:
            status = st
            detail = det
            break
        if not (math.isfinite(tau_u) and math.isfinite(tau_r)):
            status = DIVERGED
            detail = D_TAU
            break
        if k > 0:  # chatter accounts of the commands (docs/metrics.md)
            wi = (k * N_WINDOWS) // (N + 1)
            for c in range(2):
                cur = tau_u if c == 0 else tau_r
                prev = tu_prev if c == 0 else tr_prev
                a = abs(cur)
                chat[c, wi, 0] += 1.0
                chat[c, wi, 3] += a
                if a > chat[c, wi, 4]:
                    chat[c, wi, 4] = a
                if cur * prev < 0.0:
                    chat[c, wi, 1] += 1.0
                    chat[c, wi, 2] += 0.5 * abs(cur - prev)
        tu_prev = tau_u
        tr_prev = tau_r
        R_n_prev = R_n
        tu, tr, su, sr, acs = actuator_step(tau_u, tau_r, acs, pa)
        if abs(tu) > bound or abs(tr) > bound:  # the command, after the actuator's limits
            status = DIVERGED
            detail = D_COMMAND
            if streak >= sat_need and R_n >= RN_NEAR:  # run away near the bound, saturated
                status = INFEASIBLE
                detail = D_SATURATED
            break
        Qu, Qr, qs_u, qs_r, du, dr = _send(tu, tr, qs_u, qs_r, Qu_prev, Qr_prev, pqu, pqr)
        trans_u += du
        trans_r += dr
        Qu_prev = Qu
        Qr_prev = Qr
        ts_k = ts
        tau, tsu, tsr, lsig, tsig, ls, ts = _deliver(k, Ts, Qu, Qr, du + dr > 0, ls, ts, pl, pt)
        sat_u += su or tsu
        sat_r += sr or tsr
        streak = streak + 1 if su or tsu or sr or tsr else 0
        if k > 0:  # total variation of the applied forces (docs/metrics.md)
            tv_u += abs(tau[0] - X_prev)
            tv_r += abs(tau[2] - N_prev)
        X_prev = tau[0]
        N_prev = tau[2]
        if not R_e < pf[B_INF]:  # outside the final bound: not settled yet
            last_out = t
        if k >= k_win:
            sumsq += R_e * R_e
            nwin += 1
        samples = k + 1
        final_re = R_e
        if k < N:  # the applied forces are held over [t_k, t_k + Ts]
            effort_u += tau[0] * tau[0] * Ts
            effort_r += tau[2] * tau[2] * Ts
            iae += R_e * Ts  # left Riemann sums over the samples (docs/metrics.md)
            itae += t * R_e * Ts
        w = disturbance_stages(t, Ts, ds, pd)
        if k % log_every == 0:
            rec[rows, 0] = t
            o = store(rec, rows, 1, eta_nu)
            o = store(rec, rows, o, (ref[0], ref[1], ref[2]))
            o = store(rec, rows, o, (R_e, R_n, b1))
            o = store(rec, rows, o, sig)
            o = store(rec, rows, o, (tau_u, tau_r))
            o = store(rec, rows, o, cs)
            o = store(rec, rows, o, (Qu, Qr))
            o = store(rec, rows, o, w[0])
            o = store(rec, rows, o, ds)
            o = store(rec, rows, o, lsig)
            o = store(rec, rows, o, tsig)
            store(rec, rows, o, ts_k)
            rows += 1
        if k == N:
            break
        xs = rk4_step(t, Ts, xs, tau, w, pv, pr)
        ds = disturbance_update(t, Ts, ds, pd)
        det = _state_trouble(xs, cs_next, bound)
        if det != D_NONE:
            status = DIVERGED
            detail = det
            t_end = t + Ts
            break
        cs = cs_next
    o = store(last_sig, 0, 0, (R_e, R_n, b1))
    o = store(last_sig, 0, o, sig)
    store(last_sig, 0, o, (tau_u, tau_r))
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
    info[I_RN_PREV] = R_n_prev
    info[I_SPEED] = vmath.sqrt(eta_nu[3] * eta_nu[3] + eta_nu[4] * eta_nu[4])
    info[I_REF_SPEED] = vmath.sqrt(ref[3] * ref[3] + ref[4] * ref[4])
    info[I_IAE] = iae
    info[I_ITAE] = itae
    info[I_TV_U] = tv_u
    info[I_TV_R] = tv_r
    info[I_LAST_OUT] = last_out
    info[I_SAT_STREAK] = streak
    info[I_APPLIED_U] = X_prev
    info[I_APPLIED_R] = N_prev
    info[I_CMD_U] = tu_prev  # the last commands computed in full
    info[I_CMD_R] = tr_prev
    return rows


@kernel
def run_many(proto, P, Ts, N, k_win, n_columns, info, last_sig, chat):
    """:func:`run_loop` for every row of ``P``, each the per-case arguments of one case
    (:mod:`usvtrack.sim.flat`: ``eta_nu0, pv, … pf, bound, stop_at_bound``) rebuilt with the
    types of ``proto``, recording sample 0 only (summaries); case ``i`` fills ``info[i]``,
    ``last_sig[i]`` and ``chat[i]``. The same compiled :func:`run_loop` a single run calls,
    on the same values: the same bits."""
    rec = np.empty((1, n_columns))
    for i in range(P.shape[0]):
        a, _ = unflatten(proto, P[i], 0)
        run_loop(a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9], a[10], a[11], Ts,
                 N, N + 1, k_win, a[12], a[13], rec, last_sig[i:i + 1], info[i], chat[i])


# ------------------------------------------------------------------------------------------------
# the same loop driven from outside, one call per agent step (usvtrack.envs)
# ------------------------------------------------------------------------------------------------
@kernel
def env_init(eta_nu0, pr, pd, pa, pqu, pqr, pl, pt):
    """The integrated state and the components' states at t = 0."""
    return (initial_state(eta_nu0, pr), disturbance_init(pd), actuator_init(pa),
            quantizer_u_init(pqu), quantizer_r_init(pqr), link_init(pl), thruster_init(pt))


@kernel
def env_observe(t, xs, pr, pf):
    """At a sample: ``(ref, eta_nu, track, R_n, psi_e)`` — the reference output, the measured
    state, (10) and (15), the normalised error (16) and the line-of-sight heading error."""
    ref, eta_nu, track = _measure(t, xs, pr, pf)
    psi_los = math.atan2(track[1], track[0])
    psi_e = psi_los - xs[2]
    psi_e = psi_e - 2.0 * math.pi * math.floor((psi_e + math.pi) / (2.0 * math.pi))
    return ref, eta_nu, track, track[2] / track[3], psi_e


@kernel
def env_observation(t, xs, pr, pf):
    """The environment's observation at a sample (``usvtrack.envs.OBSERVATION_NAMES``): the
    position error in the body axes, R_e, the line-of-sight heading error, ν, the reference's
    rates, b1 and R_n."""
    ref, eta_nu, track, R_n, psi_e = env_observe(t, xs, pr, pf)
    c, s = math.cos(eta_nu[2]), math.sin(eta_nu[2])
    return (c * track[0] + s * track[1], -s * track[0] + c * track[1], track[2], psi_e,
            eta_nu[3], eta_nu[4], eta_nu[5], ref[3], ref[4], ref[5], track[3], R_n)


@kernel
def env_advance_many(ks, n, states, taus, Q_prev, pv, pr, pd, pa, pqu, pqr, pl, pt, pf, Ts, N,
                     bound, stop_at_bound, obs, status, trans):
    """:func:`env_advance` for many copies of one world in one call: copy ``i`` holds
    ``taus[i]`` over its next ``n`` samples; ``states`` (a typed list), ``ks``, ``Q_prev`` are
    updated in place; ``obs[i]``, ``status[i]``, ``trans[i]`` receive its observation, status
    and transmissions."""
    for i in range(len(states)):
        k, st, s, _d, Q, tr, _e, _sat = env_advance(
            ks[i], n, states[i], taus[i, 0], taus[i, 1], (Q_prev[i, 0], Q_prev[i, 1]), pv, pr,
            pd, pa, pqu, pqr, pl, pt, pf, Ts, N, bound, stop_at_bound)
        ks[i] = k
        states[i] = st
        Q_prev[i, 0] = Q[0]
        Q_prev[i, 1] = Q[1]
        status[i] = s
        trans[i, 0] = tr[0]
        trans[i, 1] = tr[1]
        o = env_observation(k * Ts, st[0], pr, pf)
        for j in range(len(o)):
            obs[i, j] = o[j]


@kernel
def env_advance(k, n, state, tau_u, tau_r, Q_prev, pv, pr, pd, pa, pqu, pqr, pl, pt, pf, Ts, N,
                bound, stop_at_bound):
    """Hold the command ``(τ_u, τ_r)`` over samples ``k … k+n−1`` (or to the horizon ``N``):
    actuator, quantizers, link, thrusters, RK4, exactly as :func:`run_loop` does after its
    controller. Returns
    ``(k, state, status, detail, Q, transmissions, effort, saturated)`` at the sample reached;
    ``status`` is not OK as soon as the state diverges or (``stop_at_bound``) R_n reaches 1."""
    xs, ds, acs, qs_u, qs_r, ls, ts = state
    Qu_prev, Qr_prev = Q_prev
    trans_u = 0
    trans_r = 0
    effort_u = 0.0
    effort_r = 0.0
    sat_u = 0
    sat_r = 0
    status = OK
    detail = D_NONE
    Qu = Qu_prev
    Qr = Qr_prev
    end = min(k + n, N)
    while k < end:
        t = k * Ts
        tu, tr, su, sr, acs = actuator_step(tau_u, tau_r, acs, pa)
        Qu, Qr, qs_u, qs_r, du, dr = _send(tu, tr, qs_u, qs_r, Qu_prev, Qr_prev, pqu, pqr)
        trans_u += du
        trans_r += dr
        Qu_prev = Qu
        Qr_prev = Qr
        tau, tsu, tsr, _l, _t, ls, ts = _deliver(k, Ts, Qu, Qr, du + dr > 0, ls, ts, pl, pt)
        sat_u += su or tsu
        sat_r += sr or tsr
        effort_u += tau[0] * tau[0] * Ts
        effort_r += tau[2] * tau[2] * Ts
        w = disturbance_stages(t, Ts, ds, pd)
        xs = rk4_step(t, Ts, xs, tau, w, pv, pr)
        ds = disturbance_update(t, Ts, ds, pd)
        k += 1
        det = _state_trouble(xs, (0.0,), bound)
        if det != D_NONE or abs(tu) > bound or abs(tr) > bound:
            status = DIVERGED
            detail = det if det != D_NONE else D_COMMAND
            break
        ref, eta_nu, track = _measure(k * Ts, xs, pr, pf)
        if stop_at_bound and not track[2] / track[3] < 1.0:
            status = PP_VIOLATED
            detail = D_RN
            break
    return (k, (xs, ds, acs, qs_u, qs_r, ls, ts), status, detail, (Qu, Qr), (trans_u, trans_r),
            (effort_u, effort_r), (sat_u, sat_r))
