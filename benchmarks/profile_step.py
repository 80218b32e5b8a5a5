"""Where a control sample's time goes: the loop with components swapped out, and the latency
against the throughput of the math functions it calls.

    python benchmarks/profile_step.py

Numba-compiled code has no symbols for a sampling profiler here, so the sample is taken apart
by difference: the same 200 s run (Scenario I, nothing recorded but sample 0) with the
quantizers, the disturbance and the controller replaced by the identity, calm water and the
open-loop law, one at a time and all together. The second table times each libm function two
ways: independent calls in a loop (throughput) and each call fed the previous result (latency).
A closed loop is the second kind — every sample needs the previous one — which is why a step
costs several times the sum of its operations' throughputs.
"""

from __future__ import annotations

import math
import time

from numba import njit

import usvtrack
from usvtrack.core import vmath
from usvtrack.sim.simulate import kernel_args, run_kernel

VARIANTS = {
    "the paper's loop (Scenario I)": [],
    "  quantizers: none": [("quantizer.u.kind", "none"), ("quantizer.r.kind", "none")],
    "  disturbance: none": [("disturbance.kind", "none")],
    "  controller: open-loop": [("controller.name", "open-loop")],
    "  all three": [("quantizer.u.kind", "none"), ("quantizer.r.kind", "none"),
                    ("disturbance.kind", "none"), ("controller.name", "open-loop")],
}
FUNCTIONS = ("math.exp(a)", "math.log(a)", "math.cos(a)", "math.sin(a)", "math.tan(a)",
             "math.atan2(a, 1.3)", "math.hypot(a, 0.3)", "math.sqrt(a)", "1.0 / a",
             "math.ceil(a)",
             # the branch-free functions of usvtrack.core.vmath (docs/speed.md): independent
             # calls in a loop vectorise, so their throughput is per element of a SIMD lane
             "vmath.exp(a)", "vmath.log(a)", "vmath.cos(a)", "vmath.sin(a)", "vmath.tan(a)",
             "vmath.atan2(a, 1.3)")


def ns_per_step(s, reps: int = 5) -> float:
    args = kernel_args(s)._replace(log_every=s.simulation.n_steps + 1)
    run_kernel(s, args, rows=1)
    best = math.inf
    for _ in range(reps):
        t0 = time.perf_counter()
        run_kernel(s, args, rows=1)
        best = min(best, time.perf_counter() - t0)
    return best / args.N * 1e9


def _pair(expr: str):
    src = (f"def thr(x, n):\n    acc = 0.0\n    for k in range(n):\n        a = x + k * 1e-7\n"
           f"        acc += {expr}\n    return acc\n"
           f"def lat(x, n):\n    a = x\n    for k in range(n):\n"
           f"        a = 0.5 + 1e-3 * ({expr})\n    return a\n")
    ns: dict = {"math": math, "vmath": vmath}
    exec(src, ns)  # noqa: S102 - fixed expressions above
    return njit(error_model="numpy")(ns["thr"]), njit(error_model="numpy")(ns["lat"])


def main() -> int:
    base = usvtrack.paper_scenario("I")
    base = base.replace(simulation=base.simulation.replace(T=200.0))
    print(f"{'one control sample (RK4 step included), best of 5':<52} {'ns':>8}")
    for label, changes in VARIANTS.items():
        print(f"{label:<52} {ns_per_step(base.set_all(changes)):8.1f}")
    print()
    print(f"{'function':<22} {'throughput ns':>14} {'latency ns':>11}")
    n = 2_000_000
    for expr in FUNCTIONS:
        thr, lat = _pair(expr)
        thr(0.3, 10)
        lat(0.3, 10)
        t0 = time.perf_counter()
        thr(0.3, n)
        t1 = time.perf_counter()
        lat(0.3, n)
        t2 = time.perf_counter()
        print(f"{expr:<22} {(t1 - t0) / n * 1e9:14.1f} {(t2 - t1) / n * 1e9:11.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
