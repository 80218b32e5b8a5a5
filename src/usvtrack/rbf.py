"""RBF network feature norm with the minimum-learning-parameter trick (7)–(8), SPEC.md §6.

``h_j(ν) = exp(−‖ν − c_j‖² / (2 σ_j²))`` and ``h = ‖[h_1 … h_m]‖``; only the scalar bounds β̂
are learned, so the controller needs ``h`` alone. Paper preset: ``m = 7``,
``c_j = 0.5 (j − 4) [1, 1, 1]``, ``σ_j = 1``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .params import ConfigError, Params, param

__all__ = ["RBFParams", "rbf_norm", "feature_norm"]

PAPER_CENTRES = tuple(tuple(0.5 * (j - 4) for _ in range(3)) for j in range(1, 8))
PAPER_WIDTHS = (1.0,) * 7


@dataclass(frozen=True)
class RBFParams(Params):
    """Centres ``c_j ∈ R³`` (over ν = [u, v, r]) and widths ``σ_j`` of the Gaussian features."""

    section = "rbf"
    centres: tuple = param(PAPER_CENTRES, kind=tuple, doc="m centres [u, v, r], one per row")
    widths: tuple = param(PAPER_WIDTHS, kind=tuple, doc="m widths sigma_j > 0")

    def validate(self) -> None:
        if len(self.centres) == 0:
            raise ConfigError("rbf.centres", list(self.centres), "must hold at least one centre")
        rows = []
        for j, c in enumerate(self.centres):
            if isinstance(c, (str, bytes)) or not hasattr(c, "__len__") or len(c) != 3:
                raise ConfigError(f"rbf.centres[{j}]", c, "must be a list of 3 numbers [u, v, r]")
            row = []
            for x in c:
                if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                    raise ConfigError(f"rbf.centres[{j}]", list(c), "must be 3 finite numbers")
                row.append(float(x))
            rows.append(tuple(row))
        object.__setattr__(self, "centres", tuple(rows))
        if len(self.widths) != len(self.centres):
            raise ConfigError("rbf.widths", list(self.widths),
                              f"must hold one width per centre ({len(self.centres)})")
        ws = []
        for j, w in enumerate(self.widths):
            if isinstance(w, bool) or not isinstance(w, (int, float)) or not (w > 0) \
                    or not math.isfinite(w):
                raise ConfigError(f"rbf.widths[{j}]", w, "must be a finite number > 0")
            ws.append(float(w))
        object.__setattr__(self, "widths", tuple(ws))

    @property
    def m(self) -> int:
        """Number of nodes."""
        return len(self.centres)

    @property
    def centre_array(self) -> np.ndarray:
        """Centres as an ``(m, 3)`` array."""
        return np.array(self.centres, dtype=np.float64).reshape(-1, 3)

    @property
    def inv_two_sigma2(self) -> np.ndarray:
        """``1/(2 σ_j²)`` per node, the kernel's form of the widths."""
        w = np.array(self.widths, dtype=np.float64)
        return 1.0 / (2.0 * w * w)


@njit(cache=True)
def rbf_norm(u, v, r, centres, inv_two_sigma2):
    """``h = ‖h(ν)‖`` for ν = [u, v, r]: ``sqrt(Σ_j exp(−2‖ν − c_j‖²/(2σ_j²)))`` (8)."""
    acc = 0.0
    for j in range(centres.shape[0]):
        du = u - centres[j, 0]
        dv = v - centres[j, 1]
        dr = r - centres[j, 2]
        hj = math.exp(-(du * du + dv * dv + dr * dr) * inv_two_sigma2[j])  # (7)
        acc += hj * hj
    return math.sqrt(acc)


def feature_norm(nu: np.ndarray, params: RBFParams) -> np.ndarray:
    """Vectorised ``h(ν)`` for ``nu[..., 3]`` (reference formulation, direct from (7))."""
    nu = np.asarray(nu, dtype=float)[..., None, :]
    d2 = ((nu - params.centre_array) ** 2).sum(axis=-1)
    hj = np.exp(-d2 / (2.0 * np.asarray(params.widths) ** 2))
    return np.sqrt((hj ** 2).sum(axis=-1))
