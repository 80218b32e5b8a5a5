"""Branch-free elementary functions for compiled kernels: ``exp``, ``log``, ``sin``/``cos``,
``tan`` and ``atan2`` written as range reduction and a polynomial.

Why not libm: a call to libm cannot be vectorised, and no vector math library is available to
numba here (docs/speed.md). These functions hold no branch, no loop of variable length and no
call: the quadrant, the power of two and the special cases are chosen by selects, by arithmetic
and by bit casts, so that LLVM can run a loop of them over many vehicles in SIMD lanes. The
same compiled function on the same value gives the same bits, in a lane or alone.

Accuracy against libm, measured by ``tests/test_vmath.py`` (units in the last place, ulp):

============  ===========================================  =======
function      domain tested                                max ulp
============  ===========================================  =======
``exp``       [-745, 710], subnormal results included      1
``log``       (0, 1.8e308], subnormal arguments included   1
``cos_sin``   |x| <= 1e5 (NaN beyond 1.6e6, see the note)  1
``tan``       |x| <= 1e5, away from the poles              3
``atan2``     every quadrant, zeros and infinities         2
``sqrt``      (0, 1.8e308], zeros, subnormals, inf, NaN    0
============  ===========================================  =======

``sqrt`` is the instruction itself (``llvm.sqrt.f64``): IEEE 754 rounds it correctly, so it has
libm's bits, without the call that ``math.sqrt`` can leave in a loop.

Sources: the reduction constants and the sine, cosine and logarithm polynomials are fdlibm's
(``e_exp.c``, ``e_log.c``, ``k_sin.c``, ``k_cos.c``, ``e_rem_pio2.c``), the arctangent's the
coefficients of fdlibm's ``s_atan.c`` on its first interval; ``exp`` uses a degree-13 Taylor
polynomial on ``|r| <= ln2/2``, whose truncation error is below 2^-60.
"""

from __future__ import annotations

import math
import struct

import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from .jit import kernel, python_version

__all__ = ["exp", "log", "cos_sin", "sin", "cos", "tan", "atan2", "sqrt", "hypot", "TRIG_MAX"]


@intrinsic
def _f64(typingctx, bits):
    """The float64 whose bit pattern is the int64 ``bits`` (a bit cast, no conversion)."""
    sig = types.float64(types.int64)

    def codegen(context, builder, sig, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return sig, codegen


@intrinsic
def _bits(typingctx, x):
    """The int64 bit pattern of the float64 ``x``."""
    sig = types.int64(types.float64)

    def codegen(context, builder, sig, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return sig, codegen


@intrinsic
def _sqrt(typingctx, x):
    """LLVM's ``llvm.sqrt.f64`` of ``x`` (converted to float64)."""
    if not isinstance(x, (types.Float, types.Integer, types.Boolean)):
        return None
    sig = types.float64(x)

    def codegen(context, builder, sig, args):
        v = context.cast(builder, args[0], sig.args[0], types.float64)
        fn = builder.module.declare_intrinsic("llvm.sqrt", [ir.DoubleType()])
        return builder.call(fn, [v])

    return sig, codegen


@python_version(_f64)
def _f64_py(bits):
    """Python: :func:`_f64` (the int64 taken modulo 2^64, as compiled code wraps it)."""
    return struct.unpack("<d", struct.pack("<Q", int(bits) & 0xFFFFFFFFFFFFFFFF))[0]


@python_version(_bits)
def _bits_py(x):
    """Python: :func:`_bits`."""
    return struct.unpack("<q", struct.pack("<d", float(x)))[0]


@python_version(_sqrt)
def _sqrt_py(x):
    """Python: :func:`_sqrt` (NaN below 0, as the instruction gives, where math.sqrt raises)."""
    x = float(x)
    return math.sqrt(x) if x >= 0.0 else math.nan


@kernel(leaf=True)
def sqrt(x):
    """``√x``, correctly rounded (IEEE 754), so the same bits as libm's ``sqrt``; NaN for
    ``x < 0``. ``math.sqrt`` compiles to libm's ``sqrt``, guarded for C's ``errno``; LLVM
    vectorises a plain loop of it, but in the whole control sample the call stayed and kept
    the loop over vehicles scalar (docs/speed.md). This is the bare instruction."""
    return _sqrt(x)


_SHIFT = 6755399441055744.0  # 1.5·2^52: (x + SHIFT) − SHIFT rounds x to the nearest integer
_LOG2E = 1.4426950408889634
_LN2_HI = 6.93147180369123816490e-01  # fdlibm ln2_hi: 32 bits, so k·LN2_HI is exact
_LN2_LO = 1.90821492927058770002e-10
_INV_FACT = tuple(1.0 / math.factorial(n) for n in range(14))


@kernel(leaf=True)
def hypot(x, y):
    """``sqrt(x² + y²)`` (within 1 ulp of libm's ``hypot``; it overflows for ``|x|, |y|``
    beyond about 1e154, where libm's does not — far beyond any speed)."""
    return sqrt(x * x + y * y)


@kernel(leaf=True)
def _pow2(k):
    """``2^k`` for ``-1022 <= k <= 1023`` from its exponent bits."""
    return _f64((k + 1023) << 52)


@kernel(leaf=True)
def exp(x):
    """``e^x``: ``x = k ln2 + r`` with ``|r| <= ln2/2``, ``e^r`` by a polynomial, times ``2^k``
    in two factors (so that subnormal results are rounded once and overflow gives inf)."""
    xc = min(max(x, -746.0), 710.0)
    kf = (xc * _LOG2E + _SHIFT) - _SHIFT
    r = (xc - kf * _LN2_HI) - kf * _LN2_LO
    f = _INV_FACT
    r2 = r * r
    r4 = r2 * r2
    r8 = r4 * r4
    # e^r = 1 + (r + r² Q(r)), Q by Estrin's scheme: a shorter chain of dependent operations
    # than Horner's (a closed loop's sample costs its latency, docs/speed.md); 1 + r first
    # would round away what the small terms add
    q0 = (f[2] + f[3] * r) + r2 * (f[4] + f[5] * r)
    q1 = (f[6] + f[7] * r) + r2 * (f[8] + f[9] * r)
    q2 = (f[10] + f[11] * r) + r2 * (f[12] + f[13] * r)
    p = 1.0 + (r + r2 * ((q0 + r4 * q1) + r8 * q2))
    k = np.int64(kf)
    k1 = k >> 1
    y = (p * _pow2(k1)) * _pow2(k - k1)
    return x if x != x else y  # NaN stays NaN


_LG = (6.666666666666735130e-01, 3.999999999940941908e-01, 2.857142874366239149e-01,
       2.222219843214978396e-01, 1.818357216161805012e-01, 1.531383769920937332e-01,
       1.479819860511658591e-01)  # fdlibm e_log.c Lg1 … Lg7
_SQRT2_HALF_BITS = 0x3FE6A09E667F3BCD  # the bits of sqrt(2)/2


@kernel(leaf=True)
def log(x):
    """``ln x``: ``x = 2^e m`` with ``sqrt(2)/2 <= m < sqrt(2)`` (from the bits; a subnormal
    ``x`` is scaled by 2^54 first), ``ln m = 2 atanh(f/(2+f))``, ``f = m − 1``, by fdlibm's
    polynomial. ``ln 0 = −inf``, ``ln x = nan`` for ``x < 0``, ``ln inf = inf``."""
    sub = x < 2.2250738585072014e-308
    xs = x * 18014398509481984.0 if sub else x  # 2^54
    b = _bits(xs)
    e = ((b - _SQRT2_HALF_BITS) >> 52) - (54 if sub else 0)  # m in [sqrt(2)/2, sqrt(2))
    m = _f64(b - (((b - _SQRT2_HALF_BITS) >> 52) << 52))
    f = m - 1.0
    s = f / (2.0 + f)
    z = s * s
    w = z * z
    t1 = w * (_LG[1] + w * (_LG[3] + w * _LG[5]))
    t2 = z * (_LG[0] + w * (_LG[2] + w * (_LG[4] + w * _LG[6])))
    R = t2 + t1
    hfsq = 0.5 * f * f
    ef = float(e)
    y = ef * _LN2_HI - ((hfsq - (s * (hfsq + R) + ef * _LN2_LO)) - f)
    y = -math.inf if x == 0.0 else y
    y = math.inf if x == math.inf else y
    return math.nan if (x < 0.0 or x != x) else y


#: |x| beyond which :func:`cos_sin` gives NaN: its reduction is exact below 2^20 π/2
TRIG_MAX = 1.6e6
_INV_PIO2 = 6.36619772367581382433e-01
_PIO2_1 = 1.57079632673412561417e+00  # fdlibm pio2_1, pio2_2: 33 bits each, so k·part is
_PIO2_2 = 6.07710050630396597660e-11  # exact for |k| < 2^20
_PIO2_2T = 2.02226624879595063154e-21  # pio2_2t: π/2 − pio2_1 − pio2_2
_S = (-1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04,
      2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10)
_C = (4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05,
      -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11)


@kernel(leaf=True)
def cos_sin(x):
    """``(cos x, sin x)``: ``x = k π/2 + (y0 + y1)``, ``|y0| <= π/4`` (fdlibm's two-round
    reduction, always both rounds), fdlibm's kernels on ``y0`` with the tail ``y1``, the
    quadrant ``k mod 4`` applied by arithmetic (a select by quadrant would be a switch, which
    LLVM does not vectorise). The reduction is exact for ``|x| < 2^20 π/2``; beyond
    :data:`TRIG_MAX` (1.6e6 rad), and for an infinite or NaN ``x``, both are NaN rather than
    inaccurate."""
    inside = abs(x) < TRIG_MAX
    xi = x if inside else 0.0
    fn = (xi * _INV_PIO2 + _SHIFT) - _SHIFT
    t = xi - fn * _PIO2_1  # exact
    w = fn * _PIO2_2  # exact
    r = t - w
    w = fn * _PIO2_2T - ((t - r) - w)
    y0 = r - w
    y1 = (r - y0) - w
    z = y0 * y0
    v = z * y0
    rs = _S[1] + z * (_S[2] + z * (_S[3] + z * (_S[4] + z * _S[5])))
    sp = y0 - ((z * (0.5 * y1 - v * rs) - y1) - v * _S[0])  # k_sin.c with its tail
    rc = z * (_C[0] + z * (_C[1] + z * _C[2])) + z * z * z * z * (_C[3] + z * (_C[4] + z * _C[5]))
    hz = 0.5 * z
    w = 1.0 - hz
    cp = w + (((1.0 - w) - hz) + (z * rc - y0 * y1))  # k_cos.c with its tail
    q = np.int64(fn)
    odd = float(q & 1)  # quadrants 1 and 3: sine and cosine swap
    sign_s = 1.0 - float(q & 2)  # quadrants 2 and 3: sine negative
    sign_c = 1.0 - float((q + 1) & 2)  # quadrants 1 and 2: cosine negative
    c = sign_c * (odd * sp + (1.0 - odd) * cp)  # exact: one of the two terms is ±0
    s = sign_s * (odd * cp + (1.0 - odd) * sp)
    return (c if inside else math.nan), (s if inside else math.nan)


@kernel(leaf=True)
def sin(x):
    """``sin x`` (see :func:`cos_sin`)."""
    return cos_sin(x)[1]


@kernel(leaf=True)
def cos(x):
    """``cos x`` (see :func:`cos_sin`)."""
    return cos_sin(x)[0]


@kernel(leaf=True)
def tan(x):
    """``tan x = sin x / cos x`` (see :func:`cos_sin`)."""
    c, s = cos_sin(x)
    return s / c


_AT = (3.33333333333329318027e-01, -1.99999999998764832476e-01, 1.42857142725034663711e-01,
       -1.11111104054623557880e-01, 9.09088713343650656196e-02, -7.69187620504482999495e-02,
       6.66107313738753120669e-02, -5.83357013379057348645e-02, 4.97687799461593236017e-02,
       -3.65315727442169155270e-02, 1.62858201153657823623e-02)  # fdlibm s_atan.c aT
_P4_HI = 7.853981852531433e-01  # π/4 to 24 bits: m·_P4_HI is exact for m = 0 … 4
_P4_LO = -2.1855695000931213e-08  # π/4 − _P4_HI
_ATAN_HALF = (4.63647609000806093515e-01, 2.26987774529616870924e-17)  # s_atan.c atanhi/lo[0]
_ATAN_ONE = (7.85398163397448278999e-01, 3.06161699786838301793e-17)  # atanhi/lo[1]: π/4


@kernel(leaf=True)
def _atan_small(t):
    """``atan t`` for ``|t| <= 7/16``: ``t − t³ P(t²)`` (fdlibm's polynomial)."""
    z = t * t
    w = z * z
    s1 = z * (_AT[0] + w * (_AT[2] + w * (_AT[4] + w * (_AT[6] + w * (_AT[8] + w * _AT[10])))))
    s2 = w * (_AT[1] + w * (_AT[3] + w * (_AT[5] + w * (_AT[7] + w * _AT[9]))))
    return t - t * (s1 + s2)


@kernel(leaf=True)
def atan2(y, x):
    """``atan2(y, x)`` in ``[−π, π]``, with IEEE's values at zeros and infinities.

    ``t = min(|x|, |y|) / max(|x|, |y|)`` in ``[0, 1]``; ``atan t = atan c + atan u`` with
    ``u = (t − c)/(1 + c t)`` and ``c = 0, 1/2, 1`` on fdlibm's intervals ``[0, 7/16)``,
    ``[7/16, 11/16)``, ``[11/16, 1]`` (``atan c`` in a high and a low part). The octant gives
    ``±(m π/4 + s atan t)`` with ``m`` in 0 … 4, ``s = ±1`` (``|y| > |x|``: ``π/2 − ·``;
    ``x < 0``, ``x = −0`` included: ``π − ·``); ``m π/4`` is an exact high part and a low part.
    """
    ax = abs(x)
    ay = abs(y)
    swap = ay > ax
    hi = ay if swap else ax
    lo = ax if swap else ay
    t = lo / (hi if hi > 0.0 else 1.0)  # atan2(±0, ±0): t = 0, and no division by zero
    t = 1.0 if (ax == math.inf and ay == math.inf) else t
    mid = t >= 0.4375
    top = t >= 0.6875
    c = 1.0 if top else (0.5 if mid else 0.0)
    c_hi = _ATAN_ONE[0] if top else (_ATAN_HALF[0] if mid else 0.0)
    c_lo = _ATAN_ONE[1] if top else (_ATAN_HALF[1] if mid else 0.0)
    u = (t - c) / (1.0 + c * t)  # exact for c = 0
    at = c_hi + (c_lo + _atan_small(u))  # atan t
    m = 0.0
    s = 1.0
    m = 2.0 - m if swap else m  # π/2 − atan t
    s = -s if swap else s
    neg_x = x < 0.0 or (x == 0.0 and math.copysign(1.0, x) < 0.0)
    m = 4.0 - m if neg_x else m  # π − (·)
    s = -s if neg_x else s
    a = m * _P4_HI + (m * _P4_LO + s * at)
    a = math.nan if (x != x or y != y) else a
    return math.copysign(a, y)
