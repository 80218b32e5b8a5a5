"""Paths and trajectories to track: a line, a circle, a sinusoid, a lemniscate, waypoints joined
by circular corners, and a CSV table interpolated by a natural cubic spline.

Every reference here is *analytic*: its output is a function of the time alone, its ``rhs``
returns ``(0, 0, 0)`` (the integrated ``η_d`` stays at ``init(p)`` and is ignored) and
``init(p)`` is ``output(0, ·, p)[:3]``. The heading is that of the path tangent,
``ψ_d = atan2(ẏ_d, ẋ_d)`` in (−π, π], and its rate
``ψ̇_d = (ẋ_d ÿ_d − ẏ_d ẍ_d) / (ẋ_d² + ẏ_d²)`` (0 where the speed is 0), except where a component
says otherwise (a CSV table with a ``psi`` column).

The waypoint and CSV references carry data of variable length: their parameter objects'
:meth:`~usvtrack.core.params.Params.kernel_params` return ``(n, array)`` (resp.
``(n, has_psi, array)``) with a 1-D float64 array, so the compiled signature does not depend on
the number of points.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core import vmath
from ..core.component import Reference
from ..core.jit import kernel
from ..core.kernels import wrap_angle
from ..core.params import ConfigError, Params, param

__all__ = ["LineParams", "Line", "CircleParams", "Circle", "SinusoidParams", "SinusoidPath",
           "LemniscateParams", "Lemniscate", "WaypointParams", "Waypoints", "CsvParams",
           "CsvTrajectory", "natural_spline", "waypoint_pieces", "read_table"]

#: bound of every coordinate [m]
XY_MAX = 1.0e6
#: bound of every speed [m/s]
U_MAX = 20.0
TWO_PI = 2.0 * math.pi

FOSSEN = ("Fossen (2011), Handbook of Marine Craft Hydrodynamics and Motion Control, Wiley, "
          "ch. 12 (trajectory and path generation)")


def _fields_array(params: Params) -> np.ndarray:
    return np.array([getattr(params, n) for n in params.field_names()], dtype=np.float64)


# ---------------------------------------------------------------------------------------------
# shared kernels
# ---------------------------------------------------------------------------------------------
@kernel
def analytic_rhs(t, c, s, eta_d, p):
    """An analytic reference integrates nothing: ``η̇_d = 0``."""
    return 0.0, 0.0, 0.0


@kernel
def tangent(xd, yd, xdd, ydd):
    """``(ψ_d, ψ̇_d)`` of the path tangent from the first and second derivatives (ψ̇_d = 0 at
    speed 0)."""
    v2 = xd * xd + yd * yd
    psi = vmath.atan2(yd, xd)
    if v2 > 0.0:
        return psi, (xd * ydd - yd * xdd) / v2
    return psi, 0.0


@kernel
def find_piece(g, n, stride, t):
    """The largest ``k`` in ``0 … n−1`` with ``g[k·stride] <= t`` (0 if there is none): a binary
    search over the start times ``g[0], g[stride], …`` (increasing)."""
    lo = 0
    hi = n - 1
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if g[mid * stride] <= t:
            lo = mid
        else:
            hi = mid - 1
    return lo


# ---------------------------------------------------------------------------------------------
# line
# ---------------------------------------------------------------------------------------------
L_X0, L_Y0, L_HEADING, L_U = range(4)


@dataclass(frozen=True)
class LineParams(Params):
    """A straight line from ``(x0, y0)`` in the direction ``heading`` at speed ``U``."""

    section = "reference"
    x0: float = param(0.0, lo=-XY_MAX, hi=XY_MAX, unit="m", doc="start x")
    y0: float = param(0.0, lo=-XY_MAX, hi=XY_MAX, unit="m", doc="start y")
    heading: float = param(0.0, lo=-TWO_PI, hi=TWO_PI, unit="rad", doc="direction of the line")
    U: float = param(0.5, lo=0.0, hi=U_MAX, unit="m/s", doc="speed along the line")

    def to_array(self) -> np.ndarray:
        """The parameters in kernel layout (``L_X0 … L_U``)."""
        return _fields_array(self)


@kernel
def line_output(t, eta_d, p):
    """``x_d = x0 + U t cos(heading)``, ``y_d = y0 + U t sin(heading)``, ``ψ_d = heading``
    (wrapped), ``ψ̇_d = 0``."""
    c = vmath.cos(p[L_HEADING])
    s = vmath.sin(p[L_HEADING])
    U = p[L_U]
    return p[L_X0] + U * t * c, p[L_Y0] + U * t * s, vmath.atan2(s, c), U * c, U * s, 0.0


@kernel
def line_init(p):
    """η_d(0): the start point and the line's heading."""
    out = line_output(0.0, (0.0, 0.0, 0.0), p)
    return out[0], out[1], out[2]


class Line(Reference):
    """A straight-line trajectory at constant speed (Fossen 2011, §12.1: straight-line paths).

    ``x_d = x0 + U t cos(heading)``, ``y_d = y0 + U t sin(heading)``; ``ψ_d`` is the heading
    wrapped into (−π, π] (also for ``U = 0``, where the point stands still).
    """

    name = "line"
    description = "straight line from (x0, y0) at a constant heading and speed"
    source = FOSSEN
    params_class = LineParams
    kernels = {"init": line_init, "rhs": analytic_rhs, "output": line_output}


# ---------------------------------------------------------------------------------------------
# circle
# ---------------------------------------------------------------------------------------------
C_XC, C_YC, C_R, C_U, C_PHASE0 = range(5)


@dataclass(frozen=True)
class CircleParams(Params):
    """A circle of radius ``R`` about ``(xc, yc)`` at the signed speed ``U``."""

    section = "reference"
    xc: float = param(0.0, lo=-XY_MAX, hi=XY_MAX, unit="m", doc="centre x")
    yc: float = param(10.0, lo=-XY_MAX, hi=XY_MAX, unit="m", doc="centre y")
    R: float = param(10.0, lo=0.0, lo_open=True, hi=XY_MAX, unit="m", doc="radius")
    U: float = param(0.5, lo=-U_MAX, hi=U_MAX, unit="m/s",
                     doc="speed; its sign is the direction (> 0: the angle increases), nonzero")
    phase0: float = param(-0.5 * math.pi, lo=-TWO_PI, hi=TWO_PI, unit="rad",
                          doc="angle of the start point seen from the centre")

    def validate(self) -> None:
        if self.U == 0.0:
            raise ConfigError(f"{self.section}.U", self.U,
                              f"must be nonzero (a number >= {-U_MAX:g} and <= {U_MAX:g}; "
                              "its sign is the direction)")

    def to_array(self) -> np.ndarray:
        """The parameters in kernel layout (``C_XC … C_PHASE0``)."""
        return _fields_array(self)


@kernel
def circle_output(t, eta_d, p):
    """``θ = phase0 + (U/R) t``; ``x_d = xc + R cos θ``, ``y_d = yc + R sin θ``,
    ``ẋ_d = −U sin θ``, ``ẏ_d = U cos θ``, ``ψ̇_d = U/R``."""
    R = p[C_R]
    U = p[C_U]
    w = U / R
    th = p[C_PHASE0] + w * t
    c = vmath.cos(th)
    s = vmath.sin(th)
    xd = -U * s
    yd = U * c
    return p[C_XC] + R * c, p[C_YC] + R * s, vmath.atan2(yd, xd), xd, yd, w


@kernel
def circle_init(p):
    """η_d(0): the start point on the circle and the tangent's heading."""
    out = circle_output(0.0, (0.0, 0.0, 0.0), p)
    return out[0], out[1], out[2]


class Circle(Reference):
    """A circle at constant speed (Fossen 2011, §12.1; a constant turning rate ``U/R``).

    Period ``2πR/|U|``; ``ψ_d = atan2(ẏ_d, ẋ_d)`` is wrapped into (−π, π].
    """

    name = "circle"
    description = "circle of radius R about (xc, yc) at a constant signed speed"
    source = FOSSEN
    params_class = CircleParams
    kernels = {"init": circle_init, "rhs": analytic_rhs, "output": circle_output}


# ---------------------------------------------------------------------------------------------
# sinusoid
# ---------------------------------------------------------------------------------------------
S_X0, S_Y0, S_HEADING, S_U, S_A, S_WAVELENGTH = range(6)


@dataclass(frozen=True)
class SinusoidParams(Params):
    """A sine wave about a base line: along-track ``U t``, cross-track ``A sin(2π U t / λ)``."""

    section = "reference"
    x0: float = param(0.0, lo=-XY_MAX, hi=XY_MAX, unit="m", doc="start x")
    y0: float = param(0.0, lo=-XY_MAX, hi=XY_MAX, unit="m", doc="start y")
    heading: float = param(0.0, lo=-TWO_PI, hi=TWO_PI, unit="rad", doc="direction of the base line")
    U: float = param(0.5, lo=0.0, lo_open=True, hi=U_MAX, unit="m/s", doc="along-track speed")
    A: float = param(2.0, lo=0.0, hi=XY_MAX, unit="m", doc="cross-track amplitude")
    wavelength: float = param(20.0, lo=0.0, lo_open=True, hi=XY_MAX, unit="m",
                              doc="wavelength along the base line")

    def to_array(self) -> np.ndarray:
        """The parameters in kernel layout (``S_X0 … S_WAVELENGTH``)."""
        return _fields_array(self)


@kernel
def sinusoid_output(t, eta_d, p):
    """Along-track ``a = U t``, cross-track ``e = A sin(k U t)`` (``k = 2π/λ``), rotated by the
    base heading; the derivatives are analytic."""
    c = vmath.cos(p[S_HEADING])
    s = vmath.sin(p[S_HEADING])
    U = p[S_U]
    A = p[S_A]
    wt = TWO_PI / p[S_WAVELENGTH] * U  # angular frequency k U
    ph = wt * t
    a = U * t
    e = A * vmath.sin(ph)
    e_d = A * wt * vmath.cos(ph)
    e_dd = -A * wt * wt * vmath.sin(ph)
    xd = U * c - e_d * s
    yd = U * s + e_d * c
    xdd = -e_dd * s
    ydd = e_dd * c
    psi, r = tangent(xd, yd, xdd, ydd)
    return p[S_X0] + a * c - e * s, p[S_Y0] + a * s + e * c, psi, xd, yd, r


@kernel
def sinusoid_init(p):
    """η_d(0): the start point and the tangent's heading."""
    out = sinusoid_output(0.0, (0.0, 0.0, 0.0), p)
    return out[0], out[1], out[2]


class SinusoidPath(Reference):
    """A sinusoidal trajectory about a straight base line (Fossen 2011, ch. 12: a path given
    by a parametrized curve, here ``(U t, A sin(2π U t/λ))`` in the base line's axes).

    The cross-track offset has period ``λ/U`` in time; the speed varies between ``U`` and
    ``U sqrt(1 + (2πA/λ)²)``.
    """

    name = "sinusoid"
    description = "sine wave of amplitude A and wavelength lambda about a straight base line"
    source = FOSSEN
    params_class = SinusoidParams
    kernels = {"init": sinusoid_init, "rhs": analytic_rhs, "output": sinusoid_output}


# ---------------------------------------------------------------------------------------------
# lemniscate
# ---------------------------------------------------------------------------------------------
G_XC, G_YC, G_A, G_TP = range(4)


@dataclass(frozen=True)
class LemniscateParams(Params):
    """A lemniscate of Gerono (figure eight) about ``(xc, yc)``, one figure eight per ``T_p``."""

    section = "reference"
    xc: float = param(0.0, lo=-XY_MAX, hi=XY_MAX, unit="m", doc="centre (crossing point) x")
    yc: float = param(0.0, lo=-XY_MAX, hi=XY_MAX, unit="m", doc="centre (crossing point) y")
    a: float = param(15.0, lo=0.0, lo_open=True, hi=XY_MAX, unit="m",
                     doc="half-width along x (the lobes reach y = +-a/2)")
    T_p: float = param(180.0, lo=0.0, lo_open=True, hi=1.0e7, unit="s",
                       doc="period: one full figure eight")

    def to_array(self) -> np.ndarray:
        """The parameters in kernel layout (``G_XC … G_TP``)."""
        return _fields_array(self)


@kernel
def lemniscate_output(t, eta_d, p):
    """``x_d = xc + a sin(ωt)``, ``y_d = yc + (a/2) sin(2ωt)``, ``ω = 2π/T_p``, with analytic
    first and second derivatives (the speed never vanishes)."""
    a = p[G_A]
    w = TWO_PI / p[G_TP]
    s1 = vmath.sin(w * t)
    c1 = vmath.cos(w * t)
    s2 = vmath.sin(2.0 * w * t)
    c2 = vmath.cos(2.0 * w * t)
    xd = a * w * c1
    yd = a * w * c2
    xdd = -a * w * w * s1
    ydd = -2.0 * a * w * w * s2
    psi, r = tangent(xd, yd, xdd, ydd)
    return p[G_XC] + a * s1, p[G_YC] + 0.5 * a * s2, psi, xd, yd, r


@kernel
def lemniscate_init(p):
    """η_d(0): the centre, heading π/4 (the crossing)."""
    out = lemniscate_output(0.0, (0.0, 0.0, 0.0), p)
    return out[0], out[1], out[2]


class Lemniscate(Reference):
    """A figure-eight trajectory: the **lemniscate of Gerono**, ``x⁴ = a²(x² − y²)`` in
    coordinates about its crossing point ``(xc, yc)``, parametrized
    ``(a sin ωt, (a/2) sin 2ωt)`` (Lawrence 1972, *A Catalog of Special Plane Curves*, Dover;
    trajectory generation as in Fossen 2011, ch. 12).

    It starts at the centre heading π/4, passes the centre again at ``T_p/2`` (heading 3π/4)
    and is periodic with period ``T_p = 2π/ω``; the speed lies between ``(√7/4) aω`` and
    ``√2 aω`` (at the centre); at the tips ``x = xc ± a`` it is ``aω``.
    """

    name = "lemniscate"
    description = "figure eight (lemniscate of Gerono) of half-width a, one loop pair per T_p"
    source = ("Lawrence (1972), A Catalog of Special Plane Curves (lemniscate of Gerono); "
              + FOSSEN)
    params_class = LemniscateParams
    kernels = {"init": lemniscate_init, "rhs": analytic_rhs, "output": lemniscate_output}


# ---------------------------------------------------------------------------------------------
# waypoints
# ---------------------------------------------------------------------------------------------
#: one piece of a waypoint path per row of W values:
#: ``[t_start, kind, x, y, a, b, c, d]`` with kind 0 (leg: start point, cos φ, sin φ, U, φ),
#: 1 (arc: centre, radius, start angle θ0, signed rate ω, unused), 2 (hold: last point, ψ) or
#: 3 (brake: start point, cos φ, sin φ, the speed U it starts from, φ; the deceleration is
#: U over the piece's duration, up to the next row's start).
W = 8
P_LEG, P_ARC, P_HOLD, P_BRAKE = 0.0, 1.0, 2.0, 3.0
#: turns smaller than this or closer to a reversal (rad) get a sharp corner (an arc would be
#: imperceptible, resp. cannot fit)
TURN_TOL = 1e-9

DEFAULT_POINTS = ((0.0, 0.0), (20.0, 0.0), (20.0, 20.0), (0.0, 20.0))


def _number(v) -> bool:
    return not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)


def waypoint_pieces(points, corner_radius: float, U: float, decel: float = 0.0) -> np.ndarray:
    """The pieces of a waypoint path as an ``(n, W)`` array (rows as documented at ``W``).

    Legs join the points; at each interior point with a turn of angle ``Δ`` a circular arc of
    radius ``r = min(corner_radius, L/tan(|Δ|/2))`` replaces the corner, where ``L`` is half the
    shorter of the two adjacent legs (so neighbouring arcs never overlap); it is tangent to both
    legs at ``r tan(|Δ|/2)`` from the point. ``corner_radius = 0``, a reversal (|Δ| within
    ``TURN_TOL`` of π) or a turn below ``TURN_TOL`` gives a sharp corner. The last row holds
    the last point from ``t = length/U`` on. With ``decel > 0`` the last leg ends in a brake
    piece: from ``U²/(2 decel)`` before the last point the speed falls at ``decel`` to 0 at the
    point (the caller checks that the last leg is that long: :func:`braking_distance`).
    """
    P = np.asarray(points, dtype=np.float64)
    d = np.diff(P, axis=0)
    length = np.hypot(d[:, 0], d[:, 1])
    u = d / length[:, None]
    m = len(P) - 1  # legs
    # the trimmed start and end of each leg, and the arc after it
    start = P[:-1].copy()
    end = P[1:].copy()
    arcs = [None] * m
    for i in range(1, m):
        cross = u[i - 1, 0] * u[i, 1] - u[i - 1, 1] * u[i, 0]
        dot = float(u[i - 1] @ u[i])
        delta = math.atan2(float(cross), dot)
        if corner_radius <= 0.0 or abs(delta) < TURN_TOL or abs(delta) > math.pi - TURN_TOL:
            continue
        half = math.tan(0.5 * abs(delta))
        r = min(corner_radius, 0.5 * float(min(length[i - 1], length[i])) / half)
        lt = r * half
        a = P[i] - lt * u[i - 1]
        b = P[i] + lt * u[i]
        sign = 1.0 if delta > 0.0 else -1.0
        normal = sign * np.array([-u[i - 1, 1], u[i - 1, 0]])
        centre = a + r * normal
        th0 = math.atan2(a[1] - centre[1], a[0] - centre[0])
        end[i - 1] = a
        start[i] = b
        arcs[i - 1] = (centre, r, th0, sign * U / r, r * abs(delta))
    rows = []
    t = 0.0
    brake = braking_distance(U, decel)
    for i in range(m):
        seg = end[i] - start[i]
        ls = float(math.hypot(seg[0], seg[1]))
        phi = math.atan2(u[i, 1], u[i, 0])
        cruise = ls - brake if i == m - 1 and decel > 0.0 else ls
        if cruise > 0.0:
            rows.append([t, P_LEG, start[i, 0], start[i, 1], u[i, 0], u[i, 1], U, phi])
            t += cruise / U
        if i == m - 1 and decel > 0.0:
            b = start[i] + max(cruise, 0.0) * u[i]
            rows.append([t, P_BRAKE, b[0], b[1], u[i, 0], u[i, 1], U, phi])
            t += U / decel
        if arcs[i] is not None:
            centre, r, th0, w, arc_len = arcs[i]
            rows.append([t, P_ARC, centre[0], centre[1], r, th0, w, 0.0])
            t += arc_len / U
    last_phi = math.atan2(u[-1, 1], u[-1, 0])
    rows.append([t, P_HOLD, P[-1, 0], P[-1, 1], last_phi, 0.0, 0.0, 0.0])
    return np.array(rows, dtype=np.float64)


def braking_distance(U: float, decel: float) -> float:
    """``U²/(2 decel)``, the distance to stop from ``U`` at ``decel`` (0 without braking)."""
    return U * U / (2.0 * decel) if decel > 0.0 else 0.0


def last_leg(points, corner_radius: float) -> float:
    """The length of the last leg that is straight: from the end of the last corner's arc (or
    the second-last point) to the last point."""
    pieces = waypoint_pieces(points, corner_radius, 1.0)
    leg = pieces[-2]
    if leg[1] != P_LEG:
        return 0.0
    return float(math.hypot(points[-1][0] - leg[2], points[-1][1] - leg[3]))


@dataclass(frozen=True)
class WaypointParams(Params):
    """Waypoints joined by straight legs with circular corners, traversed at speed ``U``."""

    section = "reference"
    points: tuple = param(DEFAULT_POINTS, kind=tuple, unit="m",
                          doc="waypoints [x, y] in order, at least two, no two consecutive equal")
    corner_radius: float = param(3.0, lo=0.0, hi=XY_MAX, unit="m",
                                 doc="radius of the corner arcs (0: sharp corners)")
    U: float = param(0.5, lo=0.0, lo_open=True, hi=U_MAX, unit="m/s", doc="speed along the path")
    decel: float = param(0.0, lo=0.0, hi=10.0, unit="m/s^2",
                         doc="> 0: brake at this deceleration to stop at the last point "
                         "(the last leg at least U^2/(2 decel) long); 0: stop there dead")

    def validate(self) -> None:
        path = f"{self.section}.points"
        if len(self.points) < 2:
            raise ConfigError(path, _plain(self.points), "must hold at least two points [x, y]")
        rows = []
        for j, pt in enumerate(self.points):
            if isinstance(pt, (str, bytes)) or not hasattr(pt, "__len__") or len(pt) != 2 \
                    or not all(_number(v) for v in pt):
                raise ConfigError(f"{path}[{j}]", _plain(pt), "must be 2 finite numbers [x, y]")
            rows.append((float(pt[0]), float(pt[1])))
            if j > 0 and rows[j] == rows[j - 1]:
                raise ConfigError(f"{path}[{j}]", _plain(pt),
                                  f"equals point {j - 1}; consecutive points must differ")
        object.__setattr__(self, "points", tuple(rows))
        if self.decel > 0.0:
            leg = last_leg(self.points, self.corner_radius)
            if braking_distance(self.U, self.decel) > leg:
                raise ConfigError(f"{self.section}.decel", self.decel,
                                  f"must be 0 or >= U^2/(2 last leg) = "
                                  f"{self.U * self.U / (2.0 * leg):.6g} (the last leg is "
                                  f"{leg:.6g} m, reference.U = {self.U:g})")
        object.__setattr__(self, "_pieces",
                           waypoint_pieces(self.points, self.corner_radius, self.U, self.decel))

    def to_array(self) -> np.ndarray:
        """The pieces (:func:`waypoint_pieces`), row after row."""
        return self._pieces.ravel().copy()

    @property
    def duration(self) -> float:
        """When the last point is reached (path length / U) [s]."""
        return float(self._pieces[-1, 0])


def _plain(v):
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    return v


@kernel
def waypoints_output(t, eta_d, p):
    """The active piece by time (binary search over the start times), then the leg, the arc
    or the hold."""
    n, g = p
    k = find_piece(g, n, W, t)
    row = k * W
    kind = g[row + 1]
    tau = t - g[row]
    if kind == P_LEG:
        c = g[row + 4]
        s = g[row + 5]
        U = g[row + 6]
        return g[row + 2] + U * tau * c, g[row + 3] + U * tau * s, g[row + 7], U * c, U * s, 0.0
    if kind == P_BRAKE:  # constant deceleration a = U/duration to rest at the last point
        c = g[row + 4]
        s = g[row + 5]
        U = g[row + 6]
        a = U / (g[row + W] - g[row])
        v = U - a * tau
        d = U * tau - 0.5 * a * tau * tau
        return g[row + 2] + d * c, g[row + 3] + d * s, g[row + 7], v * c, v * s, 0.0
    if kind == P_ARC:
        r = g[row + 4]
        w = g[row + 6]
        th = g[row + 5] + w * tau
        c = vmath.cos(th)
        s = vmath.sin(th)
        xd = -r * w * s
        yd = r * w * c
        return g[row + 2] + r * c, g[row + 3] + r * s, vmath.atan2(yd, xd), xd, yd, w
    return g[row + 2], g[row + 3], g[row + 4], 0.0, 0.0, 0.0


@kernel
def waypoints_init(p):
    """η_d(0): the first point and the first leg's heading."""
    out = waypoints_output(0.0, (0.0, 0.0, 0.0), p)
    return out[0], out[1], out[2]


class Waypoints(Reference):
    """Waypoints joined by straight legs and circular arcs, at constant speed (Fossen 2011,
    §12.4: straight lines and circular arcs between waypoints).

    Each interior corner with a turn ``Δ`` is rounded by an arc of radius
    ``min(corner_radius, L/tan(|Δ|/2))``, ``L`` half the shorter adjacent leg, tangent to both
    legs; with ``corner_radius = 0`` (or a reversal) the corner is sharp and ``ψ_d`` jumps there.
    The speed is ``U`` on legs and arcs (``ψ̇_d = ±U/r`` on an arc). After the last point is
    reached, at ``t = length/U``, the reference **stops**: it holds the last point with zero
    speed and the last leg's heading — dead, from ``U`` in one instant, unless ``decel > 0``:
    then it brakes at ``decel`` over the last ``U²/(2 decel)`` of the last leg and reaches the
    point at rest ``U/(2 decel)`` later than at full speed. Before t = 0 the first leg extends
    backwards.
    """

    name = "waypoints"
    description = "waypoints joined by straight legs and circular corners at a constant speed"
    source = FOSSEN
    params_class = WaypointParams
    kernels = {"init": waypoints_init, "rhs": analytic_rhs, "output": waypoints_output}

    @classmethod
    def kernel_params(cls, params: WaypointParams, scenario=None) -> tuple:
        """``(n, pieces)``: the number of pieces, precomputed from the points (see
        :func:`waypoint_pieces`), and the pieces row after row (:meth:`WaypointParams.to_array`)."""
        return len(params._pieces), params.to_array()


# ---------------------------------------------------------------------------------------------
# CSV table, natural cubic spline
# ---------------------------------------------------------------------------------------------
CSV_COLUMNS = ("t", "x", "y")
#: spline coefficients per interval: (a, b, c, d) for x, y and ψ
NC = 12


def natural_spline(t: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """Natural cubic spline coefficients through ``(t_i, Y_i)`` (``Y`` of shape ``(n, m)``).

    Returns ``(n−1, m, 4)``: on ``[t_i, t_{i+1}]``, ``S = a + bτ + cτ² + dτ³`` with
    ``τ = t − t_i``. The second derivatives ``M_i`` solve the tridiagonal system
    ``h_{i−1} M_{i−1} + 2(h_{i−1} + h_i) M_i + h_i M_{i+1} = 6 (Δ_i − Δ_{i−1})``
    (``Δ_i`` the slope of interval i) with ``M_0 = M_{n−1} = 0`` (natural end conditions), by the
    Thomas algorithm (Burden & Faires, *Numerical Analysis*, §3.5, Algorithm 3.4).
    """
    t = np.asarray(t, dtype=np.float64)
    Y = np.asarray(Y, dtype=np.float64)
    n = len(t)
    h = np.diff(t)
    slope = np.diff(Y, axis=0) / h[:, None]
    M = np.zeros_like(Y)
    k = n - 2
    if k > 0:
        diag = 2.0 * (h[:-1] + h[1:])
        rhs = 6.0 * (slope[1:] - slope[:-1])
        cp = np.zeros(k)
        dp = np.zeros((k, Y.shape[1]))
        for i in range(k):
            sub = h[i] if i > 0 else 0.0
            denom = diag[i] - (sub * cp[i - 1] if i > 0 else 0.0)
            if i < k - 1:
                cp[i] = h[i + 1] / denom
            dp[i] = (rhs[i] - (sub * dp[i - 1] if i > 0 else 0.0)) / denom
        M[k] = dp[k - 1]
        for i in range(k - 2, -1, -1):
            M[i + 1] = dp[i] - cp[i] * M[i + 2]
    hh = h[:, None]
    a = Y[:-1]
    b = slope - hh * (2.0 * M[:-1] + M[1:]) / 6.0
    c = 0.5 * M[:-1]
    d = (M[1:] - M[:-1]) / (6.0 * hh)
    return np.stack([a, b, c, d], axis=-1)


def read_table(path: str, field: str = "reference.path") -> tuple[np.ndarray, np.ndarray | None]:
    """The columns of a CSV file: ``(txy, psi)`` with ``txy`` of shape ``(n, 3)`` and ``psi``
    the optional heading column (None without one).

    The first row that is neither blank nor a ``#`` comment is the header; it names the columns
    ``t, x, y`` and optionally ``psi`` in any order (case and surrounding spaces ignored; other
    columns are ignored). A ConfigError at ``field`` if the file is missing or unreadable, a
    column is missing, a value is not a finite number, there are fewer than 3 rows or ``t``
    does not increase strictly.
    """
    if not isinstance(path, str) or not path:
        raise ConfigError(field, path, "must name a CSV file with columns t, x, y (and psi)")
    file = Path(path)
    if not file.is_file():
        raise ConfigError(field, path, f"no such file (relative paths are read from {Path.cwd()})")
    try:
        with file.open(newline="", encoding="utf-8") as f:
            lines = [(num, row) for num, row in enumerate(csv.reader(f), start=1)
                     if row and any(c.strip() for c in row) and not row[0].lstrip().startswith("#")]
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise ConfigError(field, path, f"cannot be read as CSV: {exc}") from None
    if not lines:
        raise ConfigError(field, path, "is empty; needs a header t, x, y (and psi) and >= 3 rows")
    header = [c.strip().lower() for c in lines[0][1]]
    missing = [c for c in CSV_COLUMNS if c not in header]
    if missing:
        raise ConfigError(field, path, f"missing column(s) {', '.join(missing)} in the header "
                          f"{header!r}; needs t, x, y (and optionally psi)")
    names = CSV_COLUMNS + (("psi",) if "psi" in header else ())
    idx = [header.index(c) for c in names]
    rows = []
    nums = []
    for num, row in lines[1:]:
        if len(row) < len(header):
            raise ConfigError(field, path, f"line {num} has {len(row)} values, the header "
                              f"{len(header)}")
        vals = []
        for name, i in zip(names, idx, strict=True):
            try:
                v = float(row[i])
            except ValueError:
                raise ConfigError(field, path, f"line {num}, column {name}: {row[i]!r} is not "
                                  "a number") from None
            if not math.isfinite(v):
                raise ConfigError(field, path, f"line {num}, column {name}: {row[i].strip()} is "
                                  "not finite")
            vals.append(v)
        rows.append(vals)
        nums.append(num)
    if len(rows) < 3:
        raise ConfigError(field, path, f"has {len(rows)} data row(s); needs at least 3")
    data = np.array(rows, dtype=np.float64)
    dt = np.diff(data[:, 0])
    if not np.all(dt > 0.0):
        j = int(np.argmin(dt > 0.0)) + 1
        raise ConfigError(field, path, f"t must increase strictly: line {nums[j]} has t = "
                          f"{data[j, 0]:g} after t = {data[j - 1, 0]:g}")
    return data[:, :3].copy(), (data[:, 3].copy() if len(names) == 4 else None)


@dataclass(frozen=True)
class CsvParams(Params):
    """A trajectory tabulated in a CSV file (columns ``t, x, y`` and optionally ``psi``)."""

    section = "reference"
    path: str = param("reference.csv", kind=str,
                      doc="CSV file with a header t, x, y (optional psi); relative to the "
                          "current directory")

    def validate(self) -> None:
        txy, psi = read_table(self.path, f"{self.section}.path")
        t = txy[:, 0]
        cols = [txy[:, 1], txy[:, 2], np.unwrap(psi) if psi is not None else np.zeros(len(t))]
        coef = natural_spline(t, np.stack(cols, axis=1))  # (n−1, 3, 4)
        object.__setattr__(self, "_array", np.concatenate([t, coef.reshape(-1)]))
        object.__setattr__(self, "_n", len(t))
        object.__setattr__(self, "_has_psi", psi is not None)

    def to_array(self) -> np.ndarray:
        """Kernel layout: the ``n`` knot times, then per interval ``NC`` spline coefficients
        ``(a, b, c, d)`` of x, y and ψ (zeros without a psi column)."""
        return self._array.copy()


@kernel
def cubic(g, base, tau):
    """Value, first and second derivative of ``a + bτ + cτ² + dτ³`` at ``g[base:base + 4]``."""
    a = g[base]
    b = g[base + 1]
    c = g[base + 2]
    d = g[base + 3]
    return (a + tau * (b + tau * (c + tau * d)), b + tau * (2.0 * c + 3.0 * d * tau),
            2.0 * c + 6.0 * d * tau)


@kernel
def csv_output(t, eta_d, p):
    """The spline at ``t`` (binary search over the knots); the end values with zero rates
    before the first and after the last time."""
    n, has_psi, g = p
    hold = False
    if t < g[0]:
        i = 0
        tau = 0.0
        hold = True
    elif t > g[n - 1]:
        i = n - 2
        tau = g[n - 1] - g[n - 2]
        hold = True
    else:
        i = find_piece(g, n - 1, 1, t)
        tau = t - g[i]
    base = n + NC * i
    x, xd, xdd = cubic(g, base, tau)
    y, yd, ydd = cubic(g, base + 4, tau)
    if has_psi != 0:
        q, r, _ = cubic(g, base + 8, tau)
        psi = wrap_angle(q)
    else:
        psi, r = tangent(xd, yd, xdd, ydd)
    if hold:
        return x, y, psi, 0.0, 0.0, 0.0
    return x, y, psi, xd, yd, r


@kernel
def csv_init(p):
    """η_d(0)."""
    out = csv_output(0.0, (0.0, 0.0, 0.0), p)
    return out[0], out[1], out[2]


class CsvTrajectory(Reference):
    """A tabulated trajectory: a CSV file of ``t, x, y`` (optionally ``psi``) interpolated by a
    natural cubic spline per coordinate, so the position has continuous first and second
    derivatives (Burden & Faires, *Numerical Analysis*, 9th ed., §3.5).

    ``ψ_d`` is the tangent's heading when the file has no ``psi`` column; with one, ψ is
    unwrapped, splined like x and y, and returned wrapped into (−π, π], its rate the spline's
    derivative. Before the first time and after the last the reference **holds** the end point
    (and heading) with zero rates. The file is read when the parameters are built (a later
    change of the file does not affect them); a relative path is relative to the current
    directory.
    """

    name = "csv"
    description = "CSV table t, x, y [, psi] interpolated by a natural cubic spline"
    source = "Burden & Faires (2011), Numerical Analysis, 9th ed., §3.5 (natural cubic splines)"
    params_class = CsvParams
    kernels = {"init": csv_init, "rhs": analytic_rhs, "output": csv_output}

    @classmethod
    def kernel_params(cls, params: CsvParams, scenario=None) -> tuple:
        """``(n, has_psi, array)`` with the spline coefficients (see :meth:`CsvParams.to_array`)."""
        return params._n, int(params._has_psi), params.to_array()

    @classmethod
    def example(cls) -> CsvParams:
        """A circle of radius 20 m at 0.5 m/s tabulated every 0.5 s, in a temporary file."""
        import tempfile

        t = np.arange(0.0, 400.0, 0.5)
        th = 0.5 * t / 20.0
        fd, name = tempfile.mkstemp(prefix="usvtrack-example-", suffix=".csv")
        with open(fd, "w", encoding="utf-8") as f:
            f.write("t,x,y\n")
            f.writelines(f"{float(a)!r},{20 * math.sin(b)!r},{20 * (1 - math.cos(b))!r}\n"
                         for a, b in zip(t, th, strict=True))
        return CsvParams(path=name)
