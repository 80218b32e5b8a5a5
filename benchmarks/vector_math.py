"""Can numba vectorise math across vehicles here? A measured first step for issue 13's SIMD path.

    python benchmarks/vector_math.py

Two questions, each answered against libm in the same run:

1. **Branch-free math in a loop over an array.** ``exp`` and ``sin``/``cos`` written as range
   reduction plus a polynomial (Cody & Waite reduction; the sine and cosine polynomials are
   fdlibm's ``__kernel_sin``/``__kernel_cos`` coefficients; ``exp`` a degree-13 Taylor polynomial
   on ``|r| <= ln2/2``; the quadrant and ``2^k`` chosen by selects and a bit cast, no branch, no
   call). The table gives ns per element for libm and for these, and the largest error of these
   against libm in units in the last place (ulp) over the sampled range.
2. **A block of vehicles.** The vessel's own RK4 step (``paper_rhs`` and ``target_rhs`` of the
   package, the same stage structure as :func:`usvtrack.sim.loop.rk4_step` without the
   disturbance and the stage rotation) over ``n`` vehicles in structure-of-arrays form, with
   libm's ``cos``/``sin`` and with the branch-free ones. It also counts packed (ymm/zmm)
   instructions in the compiled block, to show whether LLVM vectorised across vehicles.
3. **A whole control sample in a block**: the paper's law, the disturbance and the RK4 step
   of the package's own kernels, vehicle after vehicle against all vehicles advanced together
   at each sample (each vehicle's state carried in a row between samples).

Measured here (2026-12-14, 2 cores, AVX-512; docs/speed.md): the branch-free ``exp`` is 1.9
against libm's 8.6 ns an element, ``cos`` and ``sin`` 11.5 against 20.8, both within 1 ulp of
libm on the sampled ranges. The vehicle block did not vectorise with them (no packed
instruction in the compiled block): LLVM declined the loop over vehicles. But the
block alone, with libm, costs 66–71 ns a vehicle-step at n = 1024 against 128 ns for one
vehicle: independent vehicles in one loop fill the latency chain of one. That does not carry
over to a whole control sample (third table): the paper's law, the disturbance and the RK4
step cost about 280 ns a vehicle-sample one vehicle after the other and the same in a block,
with the same bits. A sample is too long for the core to overlap one vehicle with the next.

Nothing here is used by the package yet; it is the measurement the next step is planned from
(see docs/speed.md, "What stands between these numbers and the ceiling").
"""

from __future__ import annotations

import math
import re
import time

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic, overload

import usvtrack
from usvtrack.core.jit import unflatten
from usvtrack.models.reference import target_rhs
from usvtrack.models.vessel import paper_rhs
from usvtrack.sim import loop as L
from usvtrack.sim.simulate import kernel_args


@intrinsic
def _f64_from_bits(typingctx, x):
    """The float64 whose bits are the int64 ``x`` (a bit cast: no conversion)."""
    sig = types.float64(types.int64)

    def codegen(context, builder, sig, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return sig, codegen


_SHIFT = 6755399441055744.0  # 1.5·2^52: (x + SHIFT) − SHIFT rounds x to an integer
_LOG2E = 1.4426950408889634
_LN2_HI, _LN2_LO = 6.93147180369123816490e-01, 1.90821492927058770002e-10  # fdlibm's split
_INV_PIO2 = 6.36619772367581382433e-01
_PIO2 = (1.57079632673412561417e+00, 6.07710050630396597660e-11,  # fdlibm pio2_1, pio2_2,
         2.02226624871116645580e-21)  # pio2_3: the first two have 33 bits, k·part is exact
_S = (-1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04,
      2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10)
_C = (4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05,
      -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11)
_INV_FACT = tuple(1.0 / math.factorial(n) for n in range(14))


@njit(inline="always", error_model="numpy")
def bf_exp(x):
    """Branch-free ``exp``: ``2^k · P(r)``, ``x = k ln2 + r``."""
    xc = min(max(x, -708.0), 709.0)
    kf = (xc * _LOG2E + _SHIFT) - _SHIFT
    r = (xc - kf * _LN2_HI) - kf * _LN2_LO
    p = _INV_FACT[13]
    for n in range(12, -1, -1):  # a fixed trip count: unrolled
        p = p * r + _INV_FACT[n]
    y = p * _f64_from_bits((np.int64(kf) + 1023) << 52)
    y = math.inf if x > 709.782712893384 else y
    y = 0.0 if x < -745.2 else y
    return x if x != x else y


@njit(inline="always", error_model="numpy")
def bf_cos_sin(x):
    """Branch-free ``(cos x, sin x)``: quadrant by selects (accurate for |x| < 2^20·π/2)."""
    kf = (x * _INV_PIO2 + _SHIFT) - _SHIFT
    y = ((x - kf * _PIO2[0]) - kf * _PIO2[1]) - kf * _PIO2[2]
    z = y * y
    sp = y + y * z * (_S[0] + z * (_S[1] + z * (_S[2] + z * (_S[3] + z * (_S[4] + z * _S[5])))))
    hz = 0.5 * z
    w = 1.0 - hz
    cp = w + (((1.0 - w) - hz) + z * z * (_C[0] + z * (_C[1] + z * (_C[2] + z * (
        _C[3] + z * (_C[4] + z * _C[5]))))))
    q = np.int64(kf)
    odd = float(q & 1)  # quadrants 1 and 3: sine and cosine swap
    sign_s = 1.0 - float(q & 2)  # quadrants 2 and 3: sine negative
    sign_c = 1.0 - float((q + 1) & 2)  # quadrants 1 and 2: cosine negative
    s = sign_s * (odd * cp + (1.0 - odd) * sp)  # exact: one term is ±0
    c = sign_c * (odd * sp + (1.0 - odd) * cp)
    return c, s


@njit(inline="always")
def libm_cos_sin(x):
    return math.cos(x), math.sin(x)


@njit(error_model="numpy")
def _loop_libm_exp(x, out):
    for i in range(x.size):
        out[i] = math.exp(x[i])


@njit(error_model="numpy")
def _loop_bf_exp(x, out):
    for i in range(x.size):
        out[i] = bf_exp(x[i])


@njit(error_model="numpy")
def _loop_libm_cs(x, c, s):
    for i in range(x.size):
        c[i], s[i] = libm_cos_sin(x[i])


@njit(error_model="numpy")
def _loop_bf_cs(x, c, s):
    for i in range(x.size):
        c[i], s[i] = bf_cos_sin(x[i])


def _best(f, *args, reps: int = 7) -> float:
    f(*args)
    best = math.inf
    for _ in range(reps):
        t0 = time.perf_counter()
        f(*args)
        best = min(best, time.perf_counter() - t0)
    return best


def _ulp(got: np.ndarray, want: np.ndarray) -> float:
    return float(np.max(np.abs(got - want) / np.spacing(np.abs(want))))


def math_table(n: int = 1_000_000) -> list[tuple[str, float, float, float]]:
    rng = np.random.default_rng(0)
    x = rng.uniform(-700.0, 700.0, n)
    a, b = np.empty(n), np.empty(n)
    rows = [("exp", _best(_loop_libm_exp, x, a) / n * 1e9, _best(_loop_bf_exp, x, b) / n * 1e9,
             _ulp(b, a))]
    x = rng.uniform(-100.0, 100.0, n)
    c1, s1, c2, s2 = (np.empty(n) for _ in range(4))
    t1 = _best(_loop_libm_cs, x, c1, s1)
    t2 = _best(_loop_bf_cs, x, c2, s2)
    rows.append(("cos and sin", t1 / n * 1e9, t2 / n * 1e9, max(_ulp(c2, c1), _ulp(s2, s1))))
    return rows


def _block(cos_sin):
    @njit(inline="always", error_model="numpy")
    def stage(t, xs, c, s, cd, sd, tau, pv, pr):
        d = paper_rhs(c, s, (xs[3], xs[4], xs[5]), tau, (0.0, 0.0), pv)
        g = target_rhs(t, cd, sd, (xs[6], xs[7], xs[8]), pr)
        return (d[0], d[1], d[2], d[3], d[4], d[5], g[0], g[1], g[2])

    @njit(inline="always", error_model="numpy")
    def axpy(x, a, k):
        return (x[0] + a * k[0], x[1] + a * k[1], x[2] + a * k[2], x[3] + a * k[3],
                x[4] + a * k[4], x[5] + a * k[5], x[6] + a * k[6], x[7] + a * k[7],
                x[8] + a * k[8])

    @njit(inline="always", error_model="numpy")
    def rk4(t, h, xs, tau, pv, pr):
        c, s = cos_sin(xs[2])
        cd, sd = cos_sin(xs[8])
        k1 = stage(t, xs, c, s, cd, sd, tau, pv, pr)
        x2 = axpy(xs, 0.5 * h, k1)
        c, s = cos_sin(x2[2])
        cd, sd = cos_sin(x2[8])
        k2 = stage(t + 0.5 * h, x2, c, s, cd, sd, tau, pv, pr)
        x3 = axpy(xs, 0.5 * h, k2)
        c, s = cos_sin(x3[2])
        cd, sd = cos_sin(x3[8])
        k3 = stage(t + 0.5 * h, x3, c, s, cd, sd, tau, pv, pr)
        x4 = axpy(xs, h, k3)
        c, s = cos_sin(x4[2])
        cd, sd = cos_sin(x4[8])
        k4 = stage(t + h, x4, c, s, cd, sd, tau, pv, pr)
        return axpy(axpy(axpy(axpy(xs, h / 6.0, k1), h / 3.0, k2), h / 3.0, k3), h / 6.0, k4)

    @njit(error_model="numpy")
    def block(X, steps, h, pv, pr):
        for k in range(steps):
            for i in range(X.shape[1]):
                xs = (X[0, i], X[1, i], X[2, i], X[3, i], X[4, i], X[5, i], X[6, i], X[7, i],
                      X[8, i])
                tau = (10.0 + 0.01 * xs[3], 0.0, 0.5 - 0.1 * xs[5])
                y = rk4(k * h, h, xs, tau, pv, pr)
                X[0, i], X[1, i], X[2, i], X[3, i], X[4, i] = y[0], y[1], y[2], y[3], y[4]
                X[5, i], X[6, i], X[7, i], X[8, i] = y[5], y[6], y[7], y[8]

    return block


def block_table(sizes=(1, 8, 1024)) -> list[tuple[str, int, float, int]]:
    a = kernel_args(usvtrack.paper_scenario("I"))
    rows = []
    for name, cs in (("libm", libm_cos_sin), ("branch-free", bf_cos_sin)):
        blk = _block(cs)
        for n in sizes:
            X = np.zeros((9, n))
            X[2], X[6], X[8] = 0.45, 0.5, 0.05
            steps = max(10, 2_000_000 // n)
            dt = _best(blk, X, steps, 0.001, a.pv, a.pr, reps=3)
            rows.append((name, n, dt / (steps * n) * 1e9, -1))
        asm = blk.inspect_asm(blk.signatures[0])
        rows[-1] = rows[-1][:3] + (len(re.findall(r"\bv\w+pd\b[^\n]*[yz]mm", asm)),)
    return rows


def put(row, off, value):  # pragma: no cover - replaced by the overload in compiled code
    """Write the numbers of the nested tuple ``value`` into ``row[off:]`` (the order of
    :func:`usvtrack.core.jit.unflatten`); returns the next offset."""
    raise NotImplementedError


def _put_lines(ty, expr: str, count: list[int], lines: list[str]) -> None:
    if isinstance(ty, types.BaseTuple):
        for i, t in enumerate(ty.types):
            _put_lines(t, f"{expr}[{i}]", count, lines)
    elif isinstance(ty, (types.Boolean, types.Integer, types.Float)):
        lines.append(f"    row[off + {count[0]}] = {expr}")
        count[0] += 1


@overload(put)
def _put(row, off, value):
    count, lines = [0], []
    _put_lines(value, "value", count, lines)
    src = ("def impl(row, off, value):\n" + "\n".join(lines or ["    pass"])
           + f"\n    return off + {count[0]}\n")
    ns: dict = {}
    exec(src, ns)  # noqa: S102 - generated from the type alone
    return ns["impl"]


@njit(error_model="numpy")
def _first(a):
    xs = L.initial_state(a.eta_nu0, a.pr)
    ref, eta_nu, track = L._measure(0.0, xs, a.pr, a.pf)
    _status, _detail, cs = L.controller_init(0.0, eta_nu, ref, track, a.pm, a.pc)
    return (xs, cs)


@njit(error_model="numpy")
def _sample(k, Ts, carry, a):
    """A control sample of the package's own kernels (the paper's law, its disturbance and the
    RK4 step; quantizers, link and book-keeping left out)."""
    xs, cs = carry
    t = k * Ts
    ref, eta_nu, track = L._measure(t, xs, a.pr, a.pf)
    _st, _det, tau_u, tau_r, _sig, cs_next = L.controller_step(t, Ts, eta_nu, ref, track, cs,
                                                               a.pm, a.pc)
    w = L.disturbance_stages(t, Ts, (), a.pd)
    return (L.rk4_step(t, Ts, xs, (tau_u, 0.0, tau_r), w, a.pv, a.pr), cs_next)


@njit(error_model="numpy")
def _one_by_one(B, N, Ts, a, out):
    for i in range(B):
        c = _first(a)
        for k in range(N):
            c = _sample(k, Ts, c, a)
        out[i] = c[0][0]


@njit(error_model="numpy")
def _in_block(B, N, Ts, a, out):
    c0 = _first(a)
    C = np.empty((B, 64))
    for i in range(B):
        put(C[i], 0, c0)
    for k in range(N):
        for i in range(B):
            c, _ = unflatten(c0, C[i], 0)
            put(C[i], 0, _sample(k, Ts, c, a))
    for i in range(B):
        c, _ = unflatten(c0, C[i], 0)
        out[i] = c[0][0]


def sample_table(sizes=(1, 64, 1024)) -> list[tuple[int, float, float, bool]]:
    """ns per vehicle-sample of the closed loop's kernels, vehicle after vehicle against all
    vehicles advanced together at each sample (the state carried in rows), and whether both
    give the same bits."""
    s = usvtrack.paper_scenario("I")
    a, Ts = kernel_args(s), s.simulation.Ts
    out1, out2 = np.empty(max(sizes)), np.empty(max(sizes))
    _one_by_one(2, 10, Ts, a, out1)
    _in_block(2, 10, Ts, a, out2)
    rows = []
    for B in sizes:
        N = max(200, 1_000_000 // B)
        t1 = _best(_one_by_one, B, N, Ts, a, out1, reps=3)
        t2 = _best(_in_block, B, N, Ts, a, out2, reps=3)
        rows.append((B, t1 / (B * N) * 1e9, t2 / (B * N) * 1e9,
                     bool(np.array_equal(out1[:B], out2[:B]))))
    return rows


def main() -> None:
    print("| function | libm [ns/element] | branch-free [ns/element] | max error [ulp] |")
    print("|---|---|---|---|")
    for name, t1, t2, ulp in math_table():
        print(f"| {name} | {t1:.2f} | {t2:.2f} | {ulp:.1f} |")
    print()
    print("| vessel RK4 step over n vehicles | n | ns per vehicle-step | packed ops in the block |")
    print("|---|---|---|---|")
    for name, n, ns, packed in block_table():
        print(f"| {name} cos/sin | {n} | {ns:.1f} | {packed if packed >= 0 else ''} |")
    print()
    print("| control sample (paper's law, disturbance, RK4) | vehicles | one by one [ns] | "
          "in a block [ns] | same bits |")
    print("|---|---|---|---|---|")
    for B, t1, t2, same in sample_table():
        print(f"| Scenario I | {B} | {t1:.1f} | {t2:.1f} | {same} |")


if __name__ == "__main__":
    main()
