"""Can numba vectorise math across vehicles here? A measured first step for issue 13's SIMD path.

    python benchmarks/vector_math.py [--remarks]

``--remarks`` prints LLVM's reasons for not vectorising the loop over vehicles of a whole control
sample (its ``loop-vectorize`` remarks, counted): what the kernels of a sample would have to lose
for a block of vehicles to run in SIMD lanes.

Three questions, each answered against libm in the same run:

1. **Branch-free math in a loop over an array.** ``exp`` and ``cos_sin`` of
   :mod:`usvtrack.core.vmath` (range reduction and a polynomial; the quadrant and ``2^k`` by
   arithmetic and bit casts: no branch, no call). The table gives ns per element for libm and
   for these, and the largest error of these against libm in units in the last place (ulp)
   over the sampled range.
2. **A block of vehicles.** The vessel's own RK4 step (``paper_rhs`` and ``target_rhs`` of the
   package, the same stage structure as :func:`usvtrack.sim.loop.rk4_step` without the
   disturbance and the stage rotation) over ``n`` vehicles in structure-of-arrays form, with
   libm's ``cos``/``sin`` and with the branch-free ones. It also counts packed (ymm/zmm)
   instructions in the compiled block, to show whether LLVM vectorised across vehicles.
3. **A whole control sample in a block**: the paper's law, the disturbance and the RK4 step
   of the package's own kernels, vehicle after vehicle against all vehicles advanced together
   at each sample (each vehicle's state carried in a row between samples).
4. **The same sample vectorised**: the same kernels with their libm calls rebound to
   :mod:`usvtrack.core.vmath`, inlined, over a block whose loop LLVM vectorises
   (``benchmarks/_vectorised_sample.py``, in a process of its own: the recipe's four parts
   are in its docstring), one vehicle after another against the block, and whether both give
   the same bits.

Measured here (2026-12-14, 2 cores, AVX-512; docs/speed.md): the branch-free ``exp`` is 1.7
against libm's 8.6 ns an element, ``cos`` and ``sin`` 2.9 against 20.9, both within 1 ulp of
libm. The vessel's RK4 step over a block of vehicles vectorises with them: 32 ns a vehicle-step
against 127 ns for one vehicle with libm (72 ns in a block with libm, which the core overlaps
but cannot vectorise). A whole control sample does not vectorise yet (third table; the
reasons: ``--remarks``), and in a block without SIMD it costs what it costs one vehicle after
the other.

The package's kernels do not call :mod:`usvtrack.core.vmath` yet; this is the measurement the
next step is planned from (docs/speed.md, "What stands between these numbers and the ceiling").
"""

from __future__ import annotations

import math
import re

import numpy as np
from numba import njit, types
from numba.extending import overload

import _sample_kernels as S
import usvtrack
from usvtrack.core import vmath
from usvtrack.core.jit import unflatten
from usvtrack.models.paper_vessel import paper_rhs
from usvtrack.models.target import target_rhs
from usvtrack.sim.simulate import kernel_args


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
        out[i] = vmath.exp(x[i])


@njit(error_model="numpy")
def _loop_libm_cs(x, c, s):
    for i in range(x.size):
        c[i], s[i] = libm_cos_sin(x[i])


@njit(error_model="numpy")
def _loop_bf_cs(x, c, s):
    for i in range(x.size):
        c[i], s[i] = vmath.cos_sin(x[i])


_best = S.best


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
    P = kernel_args(usvtrack.paper_scenario("I")).case.parts
    rows = []
    for name, cs in (("libm", libm_cos_sin), ("branch-free", vmath.cos_sin)):
        blk = _block(cs)
        for n in sizes:
            X = np.zeros((9, n))
            X[2], X[6], X[8] = 0.45, 0.5, 0.05
            steps = max(10, 2_000_000 // n)
            dt = _best(blk, X, steps, 0.001, P.vessel, P.reference, reps=3)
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


_first = njit(error_model="numpy")(S.first)
_sample = njit(error_model="numpy")(S.sample)
_one_by_one = njit(error_model="numpy")(S.one_by_one(_first, _sample))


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
    a, Ts = kernel_args(s).case, s.simulation.Ts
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


def vectorised_table() -> dict:
    """The fourth table's numbers, from ``_vectorised_sample.py`` run in a child process (its
    rebinding of the kernels' math and its LLVM options hold for the whole process)."""
    import json
    import subprocess
    import sys
    from pathlib import Path

    child = Path(__file__).with_name("_vectorised_sample.py")
    done = subprocess.run([sys.executable, str(child)], capture_output=True, text=True,
                          check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def remarks() -> None:
    """Compile the whole-sample block afresh with LLVM's loop-vectorize remarks on; print them,
    counted (stderr is where LLVM writes them, so they are read back from a child)."""
    import subprocess
    import sys
    from collections import Counter

    code = ("import llvmlite.binding as llvm\n"
            "llvm.set_option('', '--pass-remarks-missed=loop-vectorize')\n"
            "llvm.set_option('', '--pass-remarks-analysis=loop-vectorize')\n"
            "import sys; sys.path.insert(0, 'benchmarks')\n"
            "import vector_math as vm\nvm.sample_table(sizes=(8,))\n")
    err = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True).stderr
    found = Counter(line.split("remark: <unknown>:0:0: ")[-1].strip()
                    for line in err.splitlines() if "remark:" in line)
    print("| loop-vectorize remark (whole-sample blocks) | times |")
    print("|---|---|")
    for text, n in found.most_common():
        print(f"| {text} | {n} |")


def main() -> None:
    import sys

    if "--remarks" in sys.argv:
        remarks()
        return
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
    print()
    v = vectorised_table()
    print("| the same sample, vmath, vectorised | vehicles | one by one [ns] | in a block [ns] | "
          "same bits |")
    print("|---|---|---|---|---|")
    for B, t1, t2, same in v["rows"]:
        print(f"| Scenario I | {B} | {t1:.1f} | {t2:.1f} | {same} |")
    print(f"\n(block loop: {v['packed']} packed instructions; compiled in {v['compile_s']:.1f} s)")


if __name__ == "__main__":
    main()
