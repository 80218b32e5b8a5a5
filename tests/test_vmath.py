"""The branch-free elementary functions of usvtrack.core.vmath: accuracy against libm, IEEE's
special values, the same bits in a SIMD lane and alone, and that LLVM does vectorise them."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from numba import njit

from usvtrack.core import vmath

RNG = np.random.default_rng(20261214)


def _ulp(got: np.ndarray, want: np.ndarray) -> float:
    """Largest |got − want| in units in the last place of ``want`` (inf where one is not
    finite and the other differs)."""
    got, want = np.asarray(got, float), np.asarray(want, float)
    same = (got == want) | (np.isnan(got) & np.isnan(want))
    err = np.where(same, 0.0, np.abs(got - want) / np.spacing(np.abs(want)))
    return float(np.nan_to_num(err, nan=np.inf).max())


@njit(error_model="numpy")  # as every kernel: no division check, no branch
def _map1(f, x):
    out = np.empty_like(x)
    for i in range(x.size):
        out[i] = f(x[i])
    return out


@njit(error_model="numpy")  # as every kernel: no division check, no branch
def _map2(f, y, x):
    out = np.empty_like(x)
    for i in range(x.size):
        out[i] = f(y[i], x[i])
    return out


@njit(error_model="numpy")  # as every kernel: no division check, no branch
def _map_cs(x):
    c = np.empty_like(x)
    s = np.empty_like(x)
    for i in range(x.size):
        c[i], s[i] = vmath.cos_sin(x[i])
    return c, s


def _exp_args() -> np.ndarray:
    return np.concatenate([RNG.uniform(-745.0, 709.7, 200_000), RNG.uniform(-1, 1, 50_000),
                           RNG.uniform(-745.1, -708.0, 50_000),  # subnormal results
                           [0.0, -0.0, 1.0, -1.0, 709.78, -745.13, 1e-300, -1e-300]])


def test_exp_is_within_one_ulp_of_libm_subnormal_results_included():
    x = _exp_args()
    assert _ulp(_map1(vmath.exp, x), np.array([math.exp(v) for v in x])) <= 1.0


def test_log_is_within_one_ulp_of_libm_subnormal_arguments_included():
    x = np.concatenate([np.exp(RNG.uniform(-700, 709, 200_000)), RNG.uniform(0.5, 2.0, 50_000),
                        RNG.uniform(1e-320, 1e-308, 20_000), [1.0, 2.0, 0.5, 5e-324, 1.7e308]])
    assert _ulp(_map1(vmath.log, x), np.log(x)) <= 1.0
    assert vmath.log(1.0) == 0.0


@pytest.mark.parametrize("scale", [1.0, 10.0, 1e3, 1e5])
def test_cos_and_sin_are_within_one_ulp_of_libm(scale):
    x = RNG.uniform(-scale, scale, 200_000)
    c, s = _map_cs(x)
    assert _ulp(c, np.cos(x)) <= 1.0
    assert _ulp(s, np.sin(x)) <= 1.0


def test_tan_and_atan2_are_within_three_and_two_ulp_of_libm():
    x = RNG.uniform(-1e5, 1e5, 200_000)
    x = x[np.abs(np.cos(x)) > 1e-3]  # away from the poles, where one ulp of x is many of tan
    assert _ulp(_map1(vmath.tan, x), np.tan(x)) <= 3.0
    y = np.concatenate([RNG.normal(0, 1, 100_000), RNG.normal(0, 1e-3, 50_000),
                        RNG.normal(0, 1e3, 50_000)])
    x = RNG.permutation(y) * RNG.choice([1e-3, 1.0, 1e3], y.size)
    assert _ulp(_map2(vmath.atan2, y, x), np.arctan2(y, x)) <= 2.0


SPECIAL = [0.0, -0.0, 1.0, -1.0, math.inf, -math.inf, math.nan, 5e-324, -5e-324, 1e308]


@pytest.mark.parametrize("y", SPECIAL)
@pytest.mark.parametrize("x", SPECIAL)
def test_atan2_has_ieee_values_at_zeros_infinities_and_nan(y, x):
    got, want = vmath.atan2(y, x), math.atan2(y, x)
    if math.isnan(want):
        assert math.isnan(got)
    else:
        assert got == pytest.approx(want, rel=4e-16, abs=0.0)
        assert math.copysign(1.0, got) == math.copysign(1.0, want)


def test_special_values():
    assert vmath.exp(math.inf) == math.inf and vmath.exp(710.0) == math.inf
    assert vmath.exp(-math.inf) == 0.0 and vmath.exp(-746.0) == 0.0
    assert vmath.exp(0.0) == 1.0 and math.isnan(vmath.exp(math.nan))
    assert vmath.log(0.0) == -math.inf and vmath.log(math.inf) == math.inf
    assert math.isnan(vmath.log(-1.0)) and math.isnan(vmath.log(math.nan))
    assert vmath.cos_sin(0.0) == (1.0, 0.0)
    for bad in (math.inf, -math.inf, math.nan, vmath.TRIG_MAX, -2e6):
        assert all(math.isnan(v) for v in vmath.cos_sin(bad))


def test_a_lane_gives_the_bits_of_a_call_alone():
    x = _exp_args()[::97]
    assert np.array_equal(_map1(vmath.exp, x), np.array([vmath.exp(v) for v in x]))
    y = RNG.normal(0, 3, x.size)
    assert np.array_equal(_map2(vmath.atan2, y, x), np.array([vmath.atan2(a, b)
                                                              for a, b in zip(y, x, strict=True)]))
    c, s = _map_cs(y)
    assert np.array_equal(c, [vmath.cos(v) for v in y])
    assert np.array_equal(s, [vmath.sin(v) for v in y])


def _packed(fn, *args) -> int:
    """Packed double instructions (AVX: ymm/zmm) in the loop ``fn`` compiled for ``args``."""
    fn(*args)
    asm = fn.inspect_asm(fn.signatures[fn.signatures.index(tuple(
        __import__("numba").typeof(a) for a in args))])
    return len(re.findall(r"\bv\w+pd\b[^\n]*[yz]mm", asm))


@njit(error_model="numpy")  # as every kernel: no division check, no branch
def _loop_atan2(y, x):
    """A loop of atan2 named as a global: passed as an argument (``_map2``) it is called, not
    inlined (at numba's level only direct references are), and LLVM does not inline it."""
    out = np.empty_like(x)
    for i in range(x.size):
        out[i] = vmath.atan2(y[i], x[i])
    return out


@pytest.mark.skipif(not re.search(r"\bavx2?\b", open("/proc/cpuinfo").read()
                                  if __import__("os").path.exists("/proc/cpuinfo") else ""),
                    reason="no AVX on this CPU: nothing to vectorise to")
def test_llvm_vectorises_loops_of_them():
    x = np.linspace(0.1, 10.0, 64)
    for fn, args in ((_map1, (vmath.exp, x)), (_map1, (vmath.log, x)), (_map_cs, (x,)),
                     (_loop_atan2, (x, x[::-1].copy()))):
        assert _packed(fn, *args) > 20, (fn, args[0])


@njit(error_model="numpy")  # as every kernel: no division check, no branch
def _loop_sqrt(x):
    out = np.empty_like(x)
    for i in range(x.size):
        out[i] = vmath.sqrt(x[i])
    return out


def test_sqrt_has_the_bits_of_libm():
    """IEEE 754 rounds the square root correctly, so the bare instruction and libm agree to the
    bit: the kernels' ``sqrt`` moved from ``math.sqrt`` to it without changing a result."""
    x = np.concatenate([np.exp(RNG.uniform(-740.0, 709.0, 100_000)), RNG.uniform(0, 4, 10_000),
                        [0.0, -0.0, 5e-324, 2.2e-308, 1.0, 4.0, 1.8e308, math.inf]])
    want = np.array([math.sqrt(v) for v in x])
    assert np.array_equal(_loop_sqrt(x).view(np.int64), want.view(np.int64))
    assert np.array_equal(np.array([vmath.sqrt(v) for v in x[::101]]), want[::101])
    assert math.copysign(1.0, vmath.sqrt(-0.0)) == -1.0  # sqrt(-0) = -0
    assert all(math.isnan(vmath.sqrt(v)) for v in (-1.0, -math.inf, math.nan, -5e-324))
    assert vmath.sqrt(9) == 3.0  # an integer argument is converted


@pytest.mark.skipif(not re.search(r"\bavx2?\b", open("/proc/cpuinfo").read()
                                  if __import__("os").path.exists("/proc/cpuinfo") else ""),
                    reason="no AVX on this CPU: nothing to vectorise to")
def test_llvm_vectorises_a_loop_of_sqrt():
    x = np.linspace(0.1, 10.0, 64)
    _loop_sqrt(x)
    asm = _loop_sqrt.inspect_asm(_loop_sqrt.signatures[0])
    assert re.search(r"\bvsqrtpd\b[^\n]*[yz]mm", asm)
