"""RBF network feature norm with the minimum-learning-parameter trick (7)–(8), docs/equations.md §6.

``h_j(ν) = exp(−‖ν − c_j‖² / (2 σ_j²))`` and ``h = ‖[h_1 … h_m]‖``; only the scalar bounds β̂
are learned, so the controller needs ``h`` alone. Paper preset: ``m = 7``,
``c_j = 0.5 (j − 4) [1, 1, 1]``, ``σ_j = 1``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core import vmath
from ..core.jit import kernel
from ..core.params import ConfigError, Params, param

__all__ = ["RBFParams", "rbf_norm", "feature_norm", "check_network", "PAPER_CENTRES",
           "PAPER_WIDTHS"]

PAPER_CENTRES = tuple(tuple(0.5 * (j - 4) for _ in range(3)) for j in range(1, 8))
PAPER_WIDTHS = (1.0,) * 7


def check_network(centres, widths, where: str) -> tuple[tuple, tuple]:
    """``(centres, widths)`` as tuples of floats, or a ConfigError at ``<where>.centres`` /
    ``<where>.widths``: at least one centre of 3 finite numbers, one finite width > 0 each."""
    if len(centres) == 0:
        raise ConfigError(f"{where}.centres", list(centres), "must hold at least one centre")
    rows = []
    for j, c in enumerate(centres):
        if isinstance(c, (str, bytes)) or not hasattr(c, "__len__") or len(c) != 3:
            raise ConfigError(f"{where}.centres[{j}]", c, "must be a list of 3 numbers [u, v, r]")
        row = []
        for x in c:
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                raise ConfigError(f"{where}.centres[{j}]", list(c), "must be 3 finite numbers")
            row.append(float(x))
        rows.append(tuple(row))
    if len(widths) != len(rows):
        raise ConfigError(f"{where}.widths", list(widths),
                          f"must hold one width per centre ({len(rows)})")
    ws = []
    for j, w in enumerate(widths):
        if isinstance(w, bool) or not isinstance(w, (int, float)) or not (w > 0) \
                or not math.isfinite(w):
            raise ConfigError(f"{where}.widths[{j}]", w, "must be a finite number > 0")
        ws.append(float(w))
    return tuple(rows), tuple(ws)


@dataclass(frozen=True)
class RBFParams(Params):
    """Centres ``c_j ∈ R³`` (over ν = [u, v, r]) and widths ``σ_j`` of the Gaussian features."""

    section = "rbf"
    centres: tuple = param(PAPER_CENTRES, kind=tuple, doc="m centres [u, v, r], one per row")
    widths: tuple = param(PAPER_WIDTHS, kind=tuple, doc="m widths sigma_j > 0")

    def validate(self) -> None:
        centres, widths = check_network(self.centres, self.widths, self.section)
        object.__setattr__(self, "centres", centres)
        object.__setattr__(self, "widths", widths)

    @property
    def m(self) -> int:
        """Number of nodes."""
        return len(self.centres)

    @property
    def centre_array(self) -> np.ndarray:
        """Centres as an ``(m, 3)`` array."""
        return np.array(self.centres, dtype=np.float64).reshape(-1, 3)

    @property
    def lattice(self) -> np.ndarray:
        """Kernel form of an evenly spaced, single-width network (flag 0 if it is not one).

        Layout: ``[flag, m, c_0 (3), s (3), 1/σ², ‖s‖², R_0 … R_(m−2)]`` with
        ``R_k = exp(−(2k+1)‖s‖²/σ²)`` (see :func:`rbf_norm_lattice`).
        """
        c = self.centre_array
        w = np.array(self.widths)
        m = self.m
        step = c[1] - c[0] if m > 1 else np.zeros(3)
        even = m == 1 or np.allclose(np.diff(c, axis=0), step, rtol=0.0,
                                     atol=1e-12 * (1.0 + np.abs(c).max()))
        if not (even and np.all(w == w[0])):
            return np.zeros(1)
        inv_s2 = 1.0 / (w[0] * w[0])
        ss = float(step @ step)
        k = np.arange(m - 1)
        return np.concatenate([[1.0, m], c[0], step, [inv_s2, ss],
                               np.exp(-(2 * k + 1) * ss * inv_s2)])

    @property
    def inv_two_sigma2(self) -> np.ndarray:
        """``1/(2 σ_j²)`` per node, the kernel's form of the widths."""
        w = np.array(self.widths, dtype=np.float64)
        return 1.0 / (2.0 * w * w)

    def kernel_params(self, lattice: bool = True) -> tuple[float, ...]:
        """Kernel layout: :attr:`lattice` (padded to ``10 + m − 1`` values), then the centres
        row by row (``3m``), then ``1/(2σ_j²)`` (``m``): ``9 + 5m`` values, and one more (0.0)
        for a lattice, so that the tuple's length tells the compiled code which sum to run
        (:func:`rbf_norm`). ``lattice=False`` forces the direct sum.
        """
        memo = self.__dict__.setdefault("_kernel_params", {})  # frozen: computed once each
        if lattice not in memo:
            m = self.m
            lat = self.lattice if lattice else np.zeros(1)
            head = np.zeros(9 + m)
            head[: lat.size] = lat
            head[1] = m
            pad = [0.0] if lat[0] != 0.0 else []
            memo[lattice] = tuple(float(x) for x in np.concatenate(
                [head, self.centre_array.ravel(), self.inv_two_sigma2, pad]))
        return memo[lattice]


@kernel
def _nodes(p):
    """The number of nodes m of the layout :meth:`RBFParams.kernel_params` (``9 + 5m``
    values, one more for a lattice), from the tuple's length: a constant of the compiled code,
    not a value read at run time, so that loops over the nodes have a fixed count."""
    return (len(p) - 9) // 5


@kernel
def _is_lattice(p):
    """Whether ``p`` has the lattice layout (``10 + 5m`` values), from the tuple's length: a
    constant of the compiled code, so only one of the two sums is compiled. A loop over
    vehicles in SIMD lanes would otherwise compute both, a run-time flag being a value."""
    return (len(p) - 9) % 5 == 1


@kernel
def rbf_norm(u, v, r, p):
    """``h = ‖h(ν)‖`` for ν = [u, v, r]: ``sqrt(Σ_j exp(−2‖ν − c_j‖²/(2σ_j²)))`` (8).

    ``p`` is :meth:`RBFParams.kernel_params`; when its lattice flag is set the centres are evenly
    spaced on a line with one width and :func:`rbf_norm_lattice` computes the same sum with two
    exponentials instead of ``m``.
    """
    if _is_lattice(p):
        return rbf_norm_lattice(u, v, r, p)
    m = _nodes(p)
    c = 9 + m  # offset of the centres
    w = c + 3 * m  # offset of 1/(2σ²)
    acc = 0.0
    for j in range(m):
        du = u - p[c + 3 * j]
        dv = v - p[c + 3 * j + 1]
        dr = r - p[c + 3 * j + 2]
        hj = vmath.exp(-(du * du + dv * dv + dr * dr) * p[w + j])  # (7)
        acc += hj * hj
    return vmath.sqrt(acc)


@kernel
def rbf_norm_lattice(u, v, r, lat):
    """Exact rewrite of (8) for centres ``c_j = c_0 + j s`` (j = 0 … m−1), one width σ.

    With ``w = ν − c_(j*)`` for the centre ``j*`` nearest to ν's projection on the line and
    ``k = j − j*``: ``‖ν − c_j‖² = ‖w‖² − 2k w·s + k²‖s‖²``, so
    ``h² = Σ_j exp(−‖ν − c_j‖²/σ²) = A Σ_k T_k`` with ``A = exp(−‖w‖²/σ²)`` and
    ``T_k = B^k C_k``, ``B = exp(2 w·s/σ²)``, ``C_k = exp(−k²a)``, ``a = ‖s‖²/σ²``. The terms are
    built by ratios, ``T_(k+1) = T_k · B · R_k`` with constants ``R_k = exp(−(2k+1)a)`` (and
    ``1/B`` downwards). Since ``j*`` is the nearest centre, ``|2 w·s/σ²| ≤ a`` inside the lattice
    (and outside it the far side only decays), so every ratio is at most 1: the terms shrink
    from ``T_0 = 1`` and nothing overflows.
    """
    m = _nodes(lat)
    inv_s2 = lat[8]
    ss = lat[9]
    pu = u - lat[2]
    pv = v - lat[3]
    pr = r - lat[4]
    proj = (pu * lat[5] + pv * lat[6] + pr * lat[7]) / ss if ss > 0.0 else 0.0
    js = min(max(math.floor(proj + 0.5), 0.0), m - 1.0)  # the nearest centre, as a float
    wu = pu - js * lat[5]
    wv = pv - js * lat[6]
    wr = pr - js * lat[7]
    A = vmath.exp(-(wu * wu + wv * wv + wr * wr) * inv_s2)
    ws = (wu * lat[5] + wv * lat[6] + wr * lat[7]) * 2.0 * inv_s2
    B = vmath.exp(ws)
    # both walks run over all m − 1 ratios and add only the terms inside the lattice: a fixed
    # count known to the compiler (no early exit, no branch), so a loop over vehicles of this
    # can run in SIMD lanes; a term left out adds exactly 0.0, so the sum is the same
    acc = 1.0  # T_0
    term = 1.0
    for k in range(m - 1):  # T_1, T_2, … towards the last centre
        term *= B * lat[10 + k]
        acc += term if k < m - 1 - js else 0.0
    Binv = 1.0 / B
    term = 1.0
    for k in range(m - 1):  # T_-1, T_-2, … towards the first centre
        term *= Binv * lat[10 + k]
        acc += term if k < js else 0.0
    return vmath.sqrt(A * acc)


def feature_norm(nu: np.ndarray, params: RBFParams) -> np.ndarray:
    """Vectorised ``h(ν)`` for ``nu[..., 3]`` (reference formulation, direct from (7))."""
    nu = np.asarray(nu, dtype=float)[..., None, :]
    d2 = ((nu - params.centre_array) ** 2).sum(axis=-1)
    hj = np.exp(-d2 / (2.0 * np.asarray(params.widths) ** 2))
    return np.sqrt((hj ** 2).sum(axis=-1))
