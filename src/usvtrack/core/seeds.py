"""numpy's seeded uniform numbers for many seeds at once, bit for bit, without a Generator each.

A study's case ``k`` draws from ``Generator(PCG64(SeedSequence(seed, spawn_key=(k,))))``, so that
it can be rebuilt alone. Making that generator costs about 9 µs in Python, more than a short
case's own simulation per sample budget allows. :func:`uniforms` computes the same numbers for a
whole array of keys in compiled code, following numpy's published algorithms:

* ``SeedSequence`` (numpy ``bit_generator.pyx``, after M. E. O'Neill's ``seed_seq_fe``): the
  entropy and the spawn key as 32-bit words, the run entropy padded with zeros to the pool size
  of 4 when there is a spawn key; the words hashed and mixed into a pool of 4 words
  (``hashmix``, ``mix``); ``generate_state(4, uint64)`` hashes the pool again into 8 words, paired
  little-endian into 4 64-bit words.
* ``PCG64`` (O'Neill's PCG XSL RR 128/64, numpy ``pcg64.h``): the 128-bit state
  ``s = words[0]·2⁶⁴ + words[1]`` and increment ``2·(words[2]·2⁶⁴ + words[3]) + 1``; seeding steps
  the LCG from 0, adds ``s``, steps again; each output steps first, then
  ``rotr64(hi ^ lo, state >> 122)``.
* ``Generator.random``: ``(x >> 11) · 2⁻⁵³``.

The test checks every number against numpy itself, for seeds of one to three words and keys
beyond 2³².
"""

from __future__ import annotations

import numpy as np

from .jit import kernel

__all__ = ["uniforms", "entropy_words"]

_M32 = np.uint64(0xFFFFFFFF)
_INIT_A = np.uint64(0x43B0D7E5)
_MULT_A = np.uint64(0x931E8875)
_INIT_B = np.uint64(0x8B51F9DD)
_MULT_B = np.uint64(0x58F38DED)
_MIX_L = np.uint64(0xCA01F9DD)
_MIX_R = np.uint64(0x4973F715)
_S16 = np.uint64(16)
_S32 = np.uint64(32)
_S11 = np.uint64(11)
_S58 = np.uint64(58)
_ONE = np.uint64(1)
_SIXTY_FOUR = np.uint64(64)
_SIXTY_THREE = np.uint64(63)
#: PCG's default 128-bit multiplier, high and low words
_MUL_HI = np.uint64(2549297995355413924)
_MUL_LO = np.uint64(4865540595714422341)
_TWO_M53 = 1.0 / 9007199254740992.0


def entropy_words(seed: int) -> np.ndarray:
    """The run entropy of ``SeedSequence(seed, spawn_key=(k,))``: ``seed``'s 32-bit words,
    least significant first, padded with zeros to 4 (numpy pads when there is a spawn key)."""
    if seed < 0:
        raise ValueError("a seed is a non-negative integer")
    out = [seed & 0xFFFFFFFF]
    seed >>= 32
    while seed:
        out.append(seed & 0xFFFFFFFF)
        seed >>= 32
    out += [0] * (4 - len(out))
    return np.array(out, dtype=np.uint64)


@kernel
def _hashmix(value, h):
    """``hashmix`` of SeedSequence: the hashed word and the next hash constant (32-bit)."""
    value = value ^ h
    h = (h * _MULT_A) & _M32
    value = (value * h) & _M32
    return value ^ (value >> _S16), h


@kernel
def _mix(x, y):
    """``mix`` of SeedSequence (32-bit)."""
    r = (_MIX_L * x - _MIX_R * y) & _M32
    return r ^ (r >> _S16)


@kernel
def _pool(entropy, key):
    """The 4-word pool of ``SeedSequence(entropy, spawn_key=(key,))``."""
    words = np.empty(entropy.size + 2, dtype=np.uint64)
    n = entropy.size
    words[:n] = entropy
    words[n] = key & _M32  # the key's words, least significant first (0 is one word)
    n += 1
    if key >> _S32:
        words[n] = key >> _S32
        n += 1
    h = _INIT_A
    m = np.empty(4, dtype=np.uint64)
    for i in range(4):
        m[i], h = _hashmix(words[i], h)
    for s in range(4):
        for d in range(4):
            if s != d:
                x, h = _hashmix(m[s], h)
                m[d] = _mix(m[d], x)
    for s in range(4, n):
        for d in range(4):
            x, h = _hashmix(words[s], h)
            m[d] = _mix(m[d], x)
    return m


@kernel
def _state(m):
    """``generate_state(4, uint64)`` of a pool: 8 hashed 32-bit words paired little-endian."""
    h = _INIT_B
    out = np.empty(4, dtype=np.uint64)
    for i in range(4):
        w = np.empty(2, dtype=np.uint64)
        for j in range(2):
            v = m[(2 * i + j) % 4] ^ h
            h = (h * _MULT_B) & _M32
            v = (v * h) & _M32
            w[j] = v ^ (v >> _S16)
        out[i] = w[0] | (w[1] << _S32)
    return out


@kernel
def _mul64(a, b):
    """The 128-bit product of two 64-bit words, as (high, low)."""
    a0, a1 = a & _M32, a >> _S32
    b0, b1 = b & _M32, b >> _S32
    p00, p01, p10, p11 = a0 * b0, a0 * b1, a1 * b0, a1 * b1
    mid = (p00 >> _S32) + (p01 & _M32) + (p10 & _M32)
    return p11 + (p01 >> _S32) + (p10 >> _S32) + (mid >> _S32), (mid << _S32) | (p00 & _M32)


@kernel
def _step(hi, lo, inc_hi, inc_lo):
    """One LCG step ``state · MULT + inc`` modulo 2¹²⁸."""
    p_hi, p_lo = _mul64(lo, _MUL_LO)
    p_hi = p_hi + hi * _MUL_LO + lo * _MUL_HI
    lo2 = p_lo + inc_lo
    return p_hi + inc_hi + (_ONE if lo2 < p_lo else np.uint64(0)), lo2


@kernel
def uniforms(entropy, keys, n):
    """``out[i] = Generator(PCG64(SeedSequence(seed, spawn_key=(keys[i],)))).random(n)``.

    Parameters
    ----------
    entropy : uint64 array
        :func:`entropy_words` of the seed.
    keys : uint64 array
        The spawn keys (case indices).
    n : int
        Numbers per key.
    """
    out = np.empty((keys.size, n), dtype=np.float64)
    for i in range(keys.size):
        s = _state(_pool(entropy, keys[i]))
        inc_hi = (s[2] << _ONE) | (s[3] >> np.uint64(63))  # (initseq << 1) | 1
        inc_lo = (s[3] << _ONE) | _ONE
        hi, lo = _step(np.uint64(0), np.uint64(0), inc_hi, inc_lo)
        lo2 = lo + s[1]
        hi = hi + s[0] + (_ONE if lo2 < lo else np.uint64(0))
        hi, lo = _step(hi, lo2, inc_hi, inc_lo)
        for j in range(n):
            hi, lo = _step(hi, lo, inc_hi, inc_lo)
            rot = hi >> _S58  # state >> 122
            x = hi ^ lo
            x = (x >> rot) | (x << ((_SIXTY_FOUR - rot) & _SIXTY_THREE))
            out[i, j] = np.float64(x >> _S11) * _TWO_M53
    return out
