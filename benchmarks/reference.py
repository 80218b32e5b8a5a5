"""A plain pure-Python implementation of the same per-sample equations.

This is the benchmark's yardstick (every figure of ``bench.py`` is reported as a ratio to it) and a
readable cross-check of the compiled kernel: the textbook forms throughout — the RBF norm as a
direct sum over the centres, a fresh sine and cosine at every RK4 stage, the HLQ as a relay that
walks one level per loop turn — with nothing shared with ``usvtrack``'s kernels but the scenario
object. ``tests/test_reference.py`` asserts that both agree on a short horizon.
"""

from __future__ import annotations

import math


def _wrap(a: float) -> float:
    return a - 2.0 * math.pi * math.ceil((a - math.pi) / (2.0 * math.pi))


class _HLQ:
    """SPEC.md §7 as a relay staircase, one level per loop turn (or the identity)."""

    def __init__(self, q) -> None:
        self.kind = q.kind
        self.delta = getattr(q, "delta", 0.5)
        self.tau_min = getattr(q, "tau_min", 1.0)
        self.k = 0
        self.s = 1

    def _tau(self, i):
        return self.tau_min * ((1.0 + self.delta) / (1.0 - self.delta)) ** (i - 1)

    def _level(self, k):
        i = (k + 1) // 2
        return self._tau(i) if k % 2 else self._tau(i) * (1.0 + self.delta)

    def _up(self, k):
        i = (k + 1) // 2
        return self._tau(i) if k % 2 else self._tau(i) / (1.0 - self.delta)

    def __call__(self, x: float) -> float:
        if self.kind == "none":
            return x
        if self.kind != "hlq":
            raise NotImplementedError(self.kind)
        a, sg = abs(x), (x > 0) - (x < 0)
        if self.k > 0 and sg != 0 and sg != self.s:
            self.k = 0
        if self.k == 0 and sg != 0:
            self.s = sg
        while a > self._up(self.k + 1):
            self.k += 1
        while self.k >= 1:
            if self.k == 1:
                if not a < self.tau_min / (1.0 + self.delta):
                    break
            elif not a <= self._up(self.k - 1):
                break
            self.k -= 1
        return self.s * self._level(self.k) if self.k else 0.0


def simulate_reference(cfg, n_steps: int | None = None, record: bool = True):
    """Run ``cfg`` for ``n_steps`` samples (default: its horizon) in pure Python.

    Returns ``(summary, rows)``: a dict with ``status``, ``samples``, ``max_R_n``,
    ``transmissions_u``, ``transmissions_r`` and a list of per-sample dicts (if ``record``).
    """
    V, Tg, D, P, K, B = cfg.vessel, cfg.reference, cfg.disturbance, cfg.performance, \
        cfg.controller, cfg.rbf
    Ts = cfg.simulation.Ts
    N = cfg.simulation.n_steps if n_steps is None else n_steps
    m11, m22, m33 = V.m11, V.m22, V.m33
    i0 = cfg.initial
    X = [i0.x, i0.y, i0.psi, i0.u, i0.v, i0.r, Tg.x_d0, Tg.y_d0, Tg.psi_d0]
    qu, qr = _HLQ(cfg.quantizer_u), _HLQ(cfg.quantizer_r)

    def plant(t, s, Qu, Qr):
        x, y, psi, u, v, r, xd, yd, psid = s
        wu = D.k_d * math.sin(D.omega * t)  # (73)
        wv = D.k_d * math.cos(D.omega * t)
        fu = (V.d_u * u + V.d_u2 * abs(u) * u + V.d_u3 * u * u * u) / m11  # (3)
        fv = (V.d_v * v + V.d_v2 * abs(v) * v + V.d_v3 * v * v * v) / m22
        fr = (V.d_r * r + V.d_r2 * abs(r) * r + V.d_r3 * r * r * r) / m33
        return [u * math.cos(psi) - v * math.sin(psi),  # (1)
                u * math.sin(psi) + v * math.cos(psi),
                r,
                m22 / m11 * v * r - fu + (Qu + wu) / m11,  # (2)
                -m11 / m22 * u * r - fv + wv / m22,
                (m11 - m22) / m33 * u * v - fr + (Qr + wu) / m33,  # τ_wr = τ_wu (73)
                Tg.U_d * math.cos(psid) - Tg.V_d * math.sin(psid),  # (9)
                Tg.U_d * math.sin(psid) + Tg.V_d * math.cos(psid),
                Tg.R_d]

    def errors(t, s):
        x, y, psi, u, v, r, xd, yd, psid = s
        xd_dot = Tg.U_d * math.cos(psid) - Tg.V_d * math.sin(psid)
        yd_dot = Tg.U_d * math.sin(psid) + Tg.V_d * math.cos(psid)
        x_e, y_e = xd - x, yd - y
        R_e = math.hypot(x_e, y_e)
        psi_r = math.atan2(y_e, x_e)
        xe_dot = xd_dot - (u * math.cos(psi) - v * math.sin(psi))
        ye_dot = yd_dot - (u * math.sin(psi) + v * math.cos(psi))
        psi_r_dot = (x_e * ye_dot - y_e * xe_dot) / (R_e * R_e)
        psi_e = _wrap(psi_r - psi)
        b1 = (P.b0 - P.b_inf) * math.exp(-P.l * t) + P.b_inf
        b1_dot = -P.l * (P.b0 - P.b_inf) * math.exp(-P.l * t)
        R_n = R_e / b1
        if not R_n < 1.0:
            return None
        R_t = math.tan(math.pi * R_n / 2)
        Gamma_R = math.pi * (1 + R_t * R_t) / (2 * b1)
        alpha_u = (K.k1 * R_t - R_n * b1_dot + xd_dot * math.cos(psi_r)
                   + yd_dot * math.sin(psi_r) - v * math.sin(psi_e)) / math.cos(psi_e)  # (22)
        alpha_r = K.k3 * psi_e + psi_r_dot  # (45)
        return R_e, R_n, R_t, Gamma_R, psi_e, alpha_u, alpha_r

    e0 = errors(0.0, X)
    u_c, r_c = e0[5], e0[6]  # (24), (47)
    b1h, D1h, l1h = K.beta1_hat0, K.D1_hat0, K.lambda1_hat0
    b2h, D2h, l2h = K.beta2_hat0, K.D2_hat0, K.lambda2_hat0
    rows, max_rn, status = [], 0.0, "ok"
    tx_u = tx_r = 0
    Qu_prev = Qr_prev = 0.0
    samples = 0
    for k in range(N + 1):
        t = k * Ts
        e = errors(t, X)
        if e is None:
            status = "pp_violated"
            break
        R_e, R_n, R_t, Gamma_R, psi_e, alpha_u, alpha_r = e
        max_rn = max(max_rn, R_n)
        u, v, r = X[3], X[4], X[5]
        uc_dot = (alpha_u - u_c) / K.iota1
        rc_dot = (alpha_r - r_c) / K.iota2
        u_e, r_e = u_c - u, r_c - r
        h = math.sqrt(sum(math.exp(-((u - c[0]) ** 2 + (v - c[1]) ** 2 + (r - c[2]) ** 2)
                                   / (2 * w * w)) ** 2
                          for c, w in zip(B.centres, B.widths, strict=True)))  # (7)-(8)
        eta_t = uc_dot - m22 / m11 * v * r + Gamma_R * R_t * math.cos(psi_e)
        k_u = (b1h ** 2 * h ** 2 / math.sqrt(b1h ** 2 * h ** 2 * u_e ** 2 + K.eps1)
               + D1h ** 2 / math.sqrt(D1h ** 2 * u_e ** 2 + K.eps1))  # (33)
        tus = eta_t ** 2 * u_e / math.sqrt(eta_t ** 2 * u_e ** 2 + K.eps1) + (K.k2 + k_u) * u_e
        tau_u = m11 * l1h * tus  # (31)
        eta_r = rc_dot - (m11 - m22) / m33 * u * v + psi_e
        k_r = (b2h ** 2 * h ** 2 / math.sqrt(b2h ** 2 * h ** 2 * r_e ** 2 + K.eps2)
               + D2h ** 2 / math.sqrt(D2h ** 2 * r_e ** 2 + K.eps2))  # (56)
        trs = eta_r ** 2 * r_e / math.sqrt(eta_r ** 2 * r_e ** 2 + K.eps2) + (K.k4 + k_r) * r_e
        tau_r = m33 * l2h * trs  # (54)
        Qu, Qr = qu(tau_u), qr(tau_r)
        tx_u += Qu != Qu_prev
        tx_r += Qr != Qr_prev
        Qu_prev, Qr_prev = Qu, Qr
        samples = k + 1
        if record:
            rows.append(dict(t=t, x=X[0], y=X[1], psi=X[2], u=u, v=v, r=r, R_e=R_e,
                             tau_u=tau_u, tau_r=tau_r, Q_tau_u=Qu, Q_tau_r=Qr,
                             lambda1_hat=l1h, lambda2_hat=l2h, beta1_hat=b1h, D2_hat=D2h))
        if k == N:
            break
        # RK4 with the quantized commands held
        k1 = plant(t, X, Qu, Qr)
        k2 = plant(t + Ts / 2, [a + Ts / 2 * b for a, b in zip(X, k1, strict=True)], Qu, Qr)
        k3 = plant(t + Ts / 2, [a + Ts / 2 * b for a, b in zip(X, k2, strict=True)], Qu, Qr)
        k4 = plant(t + Ts, [a + Ts * b for a, b in zip(X, k3, strict=True)], Qu, Qr)
        X = [a + Ts / 6 * (p + 2 * q + 2 * s + w)
             for a, p, q, s, w in zip(X, k1, k2, k3, k4, strict=True)]
        # forward Euler of the filters and the adaptive laws (24), (47), (34)-(36), (57)-(59)
        u_c += Ts * uc_dot
        r_c += Ts * rc_dot
        b1h, D1h, l1h = (b1h + Ts * K.c1 * (h * abs(u_e) - K.c2 * b1h),
                         D1h + Ts * K.c3 * (abs(u_e) - K.c4 * D1h),
                         l1h + Ts * K.c5 * (u_e * tus - K.c6 * l1h))
        b2h, D2h, l2h = (b2h + Ts * K.c7 * (h * abs(r_e) - K.c8 * b2h),
                         D2h + Ts * K.c9 * (abs(r_e) - K.c10 * D2h),
                         l2h + Ts * K.c11 * (r_e * trs - K.c12 * l2h))
    return dict(status=status, samples=samples, max_R_n=max_rn, transmissions_u=tx_u,
                transmissions_r=tx_r), rows
