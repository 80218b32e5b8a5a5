"""Child process of ``benchmarks/vector_math.py``: the paper's control sample with every libm call
of the package's kernels replaced by :mod:`usvtrack.core.vmath`, advanced over a block of vehicles
in one loop that LLVM vectorises. Prints one JSON line of measurements.

    python benchmarks/_vectorised_sample.py

This is the measured recipe for the batch path of issue 13 (docs/speed.md), made here by
rebinding rather than in the package, so it runs in a process of its own:

1. every elementary function from :mod:`usvtrack.core.vmath` (each kernel module's ``math`` is
   rebound to a namespace whose ``exp``, ``log``, ``sin``, ``cos``, ``tan``, ``atan2`` are
   vmath's; ``sqrt`` already is, in the package);
2. the component kernels inlined at numba's level (``inline="always"``), vmath's functions
   left to LLVM's inliner, whose threshold is raised;
3. the vehicles' states in one array, vehicle-major with a constant stride and unsigned
   indices, so LLVM can prove that lanes do not overlap (no views, no wraparound);
4. LLVM's limits on run-time checks raised (``-vectorize-scev-check-threshold``,
   ``-runtime-memory-check-threshold``).

Without any one of 1–4 the loop over vehicles is not vectorised (``--remarks`` of
vector_math.py names what stops it).
"""

from __future__ import annotations

import json
import math
import re
import sys
import time
import types

import llvmlite.binding as llvm

llvm.set_option("", "-inline-threshold=3000")
llvm.set_option("", "-vectorize-scev-check-threshold=2000")
llvm.set_option("", "-runtime-memory-check-threshold=2000")
llvm.set_option("", "-unroll-threshold=2000")

import numpy as np  # noqa: E402
from numba import njit  # noqa: E402
from numba import types as nt  # noqa: E402
from numba.extending import overload  # noqa: E402

import usvtrack.core.jit as J  # noqa: E402

STRIDE = 64  # numbers per vehicle in the block array (the carried state needs 17)


def _kernel(fn=None, *, leaf: bool = False):
    def wrap(f):
        how = "never" if f.__module__ == "usvtrack.core.vmath" else "always"
        return njit(error_model="numpy", inline=how)(f)

    return wrap if fn is None else wrap(fn)


J.kernel = _kernel  # before any kernel module is imported

from usvtrack.core import vmath  # noqa: E402

VM = types.ModuleType("vmath_as_math")
for _name in dir(math):
    if not _name.startswith("__"):
        setattr(VM, _name, getattr(math, _name))
for _name in ("exp", "log", "sin", "cos", "tan", "atan2"):
    setattr(VM, _name, getattr(vmath, _name))


@njit(inline="always", error_model="numpy")
def _hypot(x, y):
    return vmath.sqrt(x * x + y * y)


VM.hypot = _hypot

import _sample_kernels as S  # noqa: E402
import usvtrack  # noqa: E402
from usvtrack.sim.simulate import kernel_args  # noqa: E402

for _mod_name, _mod in list(sys.modules.items()):
    if _mod_name.startswith("usvtrack") and getattr(_mod, "math", None) is math \
            and _mod_name != "usvtrack.core.vmath":
        _mod.math = VM


def load(proto, C, base):  # pragma: no cover - replaced by the overload
    """``proto``'s structure with its numbers read from ``C[base:]``."""
    raise NotImplementedError


def save(C, base, value):  # pragma: no cover - replaced by the overload
    """The numbers of ``value`` written to ``C[base:]``."""
    raise NotImplementedError


def _leaves(ty, expr: str, out: list) -> None:
    if isinstance(ty, nt.BaseTuple):
        for j, t in enumerate(ty.types):
            _leaves(t, f"{expr}[{j}]", out)
    else:
        out.append((expr, ty))


def _compile(src: str):
    ns: dict = {"np": np}
    exec(src, ns)  # noqa: S102 - generated from the types alone
    return ns["impl"]


@overload(load)
def _load(proto, C, base):
    count = [0]

    def rebuild(ty):
        if isinstance(ty, nt.BaseTuple):
            return "(" + "".join(rebuild(t) + ", " for t in ty.types) + ")"
        j = count[0]
        count[0] += 1
        read = f"C[base + np.uint64({j})]"
        return f"int({read})" if isinstance(ty, nt.Integer) else read

    return _compile(f"def impl(proto, C, base):\n    return {rebuild(proto)}\n")


@overload(save)
def _save(C, base, value):
    out: list = []
    _leaves(value, "value", out)
    body = "".join(f"    C[base + np.uint64({j})] = {e}\n" for j, (e, _t) in enumerate(out))
    return _compile(f"def impl(C, base, value):\n{body}    return 0\n")


_first = njit(error_model="numpy")(S.first)
_sample = njit(error_model="numpy", inline="always")(S.sample)


@njit(error_model="numpy")
def _in_block(B, N, Ts, a, out):
    c0 = _first(a)
    C = np.empty(STRIDE * B)
    for i in range(B):
        save(C, np.uint64(i) * np.uint64(STRIDE), c0)
    for k in range(N):
        for i in range(B):  # the loop LLVM vectorises
            base = np.uint64(i) * np.uint64(STRIDE)
            save(C, base, _sample(k, Ts, load(c0, C, base), a))
    for i in range(B):
        out[i] = C[i * STRIDE]


_one_by_one = njit(error_model="numpy")(S.one_by_one(_first, _sample))


_best = S.best


def main() -> None:
    s = usvtrack.paper_scenario("I")
    a, Ts = kernel_args(s).case, s.simulation.Ts
    sizes = (1, 64, 1024)
    out1, out2 = np.empty(max(sizes)), np.empty(max(sizes))
    t0 = time.perf_counter()
    _in_block(8, 10, Ts, a, out2)
    _one_by_one(2, 10, Ts, a, out1)
    compile_s = time.perf_counter() - t0
    asm = _in_block.inspect_asm(_in_block.signatures[0])
    rows = []
    for B in sizes:
        N = max(200, 1_000_000 // B)
        t1 = _best(_one_by_one, B, N, Ts, a, out1)
        t2 = _best(_in_block, B, N, Ts, a, out2)
        rows.append([B, t1 / (B * N) * 1e9, t2 / (B * N) * 1e9,
                     bool(np.array_equal(out1[:B], out2[:B]))])
    print(json.dumps({"rows": rows, "compile_s": compile_s,
                      "packed": len(re.findall(r"\bv\w+pd\b[^\n]*[yz]mm", asm))}))


if __name__ == "__main__":
    main()
