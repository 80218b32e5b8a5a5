"""The references of usvtrack.models.paths, through their kernels: closed forms, rates
against finite differences, validation, and the kernel contract (finite tuples of the declared
lengths, ``init == output(0)[:3]``, ``rhs == 0``)."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from usvtrack.core.params import ConfigError
from usvtrack.models.paths import (
    Circle,
    CircleParams,
    CsvParams,
    CsvTrajectory,
    Lemniscate,
    LemniscateParams,
    Line,
    LineParams,
    SinusoidParams,
    SinusoidPath,
    WaypointParams,
    Waypoints,
    waypoints_output,
)

Z = (0.0, 0.0, 0.0)
FAST = settings(max_examples=40, deadline=None)


def wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def kp(comp, params):
    return comp.kernel_params(params, None)


def series(comp, params, ts) -> np.ndarray:
    """``output`` at the times ``ts`` as an ``(n, 6)`` array."""
    p = kp(comp, params)
    f = comp.kernels["output"]
    return np.array([f(float(t), Z, p) for t in ts])


def away_from(ts, knots, gap=1e-3):
    """The times of ``ts`` farther than ``gap`` from every knot."""
    return ts[np.min(np.abs(ts[:, None] - np.asarray(knots)[None, :]), axis=1) > gap]


def speed(out):
    return np.hypot(out[:, 3], out[:, 4])


def write_csv(path, t, x, y, psi=None, header=None):
    cols = [t, x, y] + ([psi] if psi is not None else [])
    names = header or ("t,x,y" + (",psi" if psi is not None else ""))
    lines = [names] + [",".join(repr(float(v)) for v in row) for row in zip(*cols, strict=True)]
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def circle_csv(tmp_path, Ts=0.5, T=60.0, R=10.0, U=0.5, psi=False):
    t = np.arange(0.0, T + Ts / 2, Ts)
    th = U / R * t
    return write_csv(tmp_path / "circle.csv", t, R * np.cos(th), R * np.sin(th),
                     th + np.pi / 2 if psi else None)


# ------------------------------------------------------------------------------- closed forms
def test_line_speed_and_heading():
    P = LineParams(x0=1.0, y0=-2.0, heading=2.5, U=0.7)
    ts = np.linspace(0.0, 100.0, 201)
    out = series(Line, P, ts)
    np.testing.assert_allclose(speed(out), 0.7, rtol=1e-14)
    np.testing.assert_allclose(out[:, 2], 2.5, rtol=0, atol=1e-15)
    np.testing.assert_allclose(out[:, 5], 0.0)
    np.testing.assert_allclose(out[:, 0], 1.0 + 0.7 * ts * math.cos(2.5), atol=1e-12)
    np.testing.assert_allclose(out[:, 1], -2.0 + 0.7 * ts * math.sin(2.5), atol=1e-12)
    # headings outside (−π, π] come out wrapped; U = 0 stands still
    out = series(Line, LineParams(heading=4.0, U=0.0), [0.0, 10.0])
    assert out[0, 2] == pytest.approx(4.0 - 2 * math.pi) and np.all(out[:, :2] == 0.0)


@pytest.mark.parametrize("U", [0.5, -1.3])
def test_circle_radius_speed_period(U):
    P = CircleParams(xc=3.0, yc=-4.0, R=7.0, U=U, phase0=0.3)
    period = 2 * math.pi * 7.0 / abs(U)
    ts = np.linspace(0.0, 2 * period, 401)
    out = series(Circle, P, ts)
    np.testing.assert_allclose(np.hypot(out[:, 0] - 3.0, out[:, 1] + 4.0), 7.0, rtol=1e-13)
    np.testing.assert_allclose(speed(out), abs(U), rtol=1e-13)
    np.testing.assert_allclose(out[:, 5], U / 7.0, rtol=1e-14)
    later = series(Circle, P, ts + period)
    np.testing.assert_allclose(later[:, :2], out[:, :2], atol=1e-9)
    np.testing.assert_allclose(wrap(later[:, 2] - out[:, 2]), 0.0, atol=1e-9)
    # not periodic before a full turn
    half = series(Circle, P, [period / 2])[0]
    assert math.hypot(half[0] - out[0, 0], half[1] - out[0, 1]) == pytest.approx(14.0)
    # start point at phase0 from the centre, tangent heading = phase0 ± π/2
    assert out[0, 0] == pytest.approx(3.0 + 7.0 * math.cos(0.3))
    assert out[0, 2] == pytest.approx(wrap(0.3 + math.copysign(math.pi / 2, U)))


def test_circle_default_starts_at_the_origin_heading_zero():
    out = series(Circle, CircleParams(), [0.0])[0]
    np.testing.assert_allclose(out[:3], 0.0, atol=1e-12)


def test_sinusoid_cross_track_is_periodic_with_its_amplitude():
    h, U, A, lam = 0.8, 0.6, 3.0, 25.0
    P = SinusoidParams(x0=2.0, y0=1.0, heading=h, U=U, A=A, wavelength=lam)
    period = lam / U
    ts = np.linspace(0.0, 3 * period, 3001)
    out = series(SinusoidPath, P, ts)
    dx, dy = out[:, 0] - 2.0, out[:, 1] - 1.0
    along = dx * math.cos(h) + dy * math.sin(h)
    cross = -dx * math.sin(h) + dy * math.cos(h)
    np.testing.assert_allclose(along, U * ts, atol=1e-10)
    np.testing.assert_allclose(cross, A * np.sin(2 * np.pi * ts * U / lam), atol=1e-10)
    assert cross.max() == pytest.approx(A, rel=1e-5) and cross.min() == pytest.approx(-A, rel=1e-5)
    later = series(SinusoidPath, P, ts + period)
    np.testing.assert_allclose(-(later[:, 0] - 2.0) * math.sin(h)
                               + (later[:, 1] - 1.0) * math.cos(h), cross, atol=1e-9)
    np.testing.assert_allclose(later[:, 3:], out[:, 3:], atol=1e-12)
    # along-track speed U, the speed at a crossing of the base line U sqrt(1 + (2πA/λ)²)
    np.testing.assert_allclose(out[:, 3] * math.cos(h) + out[:, 4] * math.sin(h), U, rtol=1e-12)
    assert speed(out)[0] == pytest.approx(U * math.hypot(1.0, 2 * math.pi * A / lam))


def test_lemniscate_is_periodic_and_crosses_its_centre():
    P = LemniscateParams(xc=5.0, yc=-3.0, a=12.0, T_p=90.0)
    ts = np.linspace(0.0, 90.0, 1801)
    out = series(Lemniscate, P, ts)
    later = series(Lemniscate, P, ts + 90.0)
    np.testing.assert_allclose(later[:, [0, 1, 3, 4, 5]], out[:, [0, 1, 3, 4, 5]], atol=1e-9)
    np.testing.assert_allclose(wrap(later[:, 2] - out[:, 2]), 0.0, atol=1e-9)
    # through the centre at 0 and T_p/2, at heading π/4 then 3π/4 (a crossing)
    for t, psi in ((0.0, math.pi / 4), (45.0, 3 * math.pi / 4)):
        o = series(Lemniscate, P, [t])[0]
        assert (o[0], o[1]) == (pytest.approx(5.0, abs=1e-12), pytest.approx(-3.0, abs=1e-12))
        assert o[2] == pytest.approx(psi)
    # half-width a, lobes ±a/2, Gerono's x⁴ = a²(x² − y²), never at rest
    x, y = out[:, 0] - 5.0, out[:, 1] + 3.0
    assert np.abs(x).max() == pytest.approx(12.0) and np.abs(y).max() == pytest.approx(6.0, 1e-4)
    np.testing.assert_allclose(x**4, 144.0 * (x**2 - y**2), atol=1e-8)
    w = 2 * math.pi / 90.0
    assert speed(out).min() >= math.sqrt(7) / 4 * 12.0 * w * (1 - 1e-9)
    # not periodic at half the period: the other lobe (y alone has period T_p/2)
    half = series(Lemniscate, P, ts[100:800] + 45.0)
    np.testing.assert_allclose(half[:, 0] - 5.0, -(out[100:800, 0] - 5.0), atol=1e-9)
    assert np.all(np.abs(half[:, 0] - out[100:800, 0]) > 1.0)


# ---------------------------------------------------------------------------------- waypoints
def corner_geometry(points, R):
    """Per interior point: (effective radius, |turn|), the rule the docstring states."""
    P = np.asarray(points, float)
    d = np.diff(P, axis=0)
    L = np.hypot(d[:, 0], d[:, 1])
    out = []
    for i in range(1, len(P) - 1):
        a, b = d[i - 1] / L[i - 1], d[i] / L[i]
        turn = abs(math.atan2(a[0] * b[1] - a[1] * b[0], a @ b))
        if R == 0 or turn < 1e-9 or turn > math.pi - 1e-9:
            out.append((0.0, turn))
        else:
            out.append((min(R, 0.5 * min(L[i - 1], L[i]) / math.tan(turn / 2)), turn))
    return out, L


def path_length(points, R):
    corners, L = corner_geometry(points, R)
    return L.sum() - sum(2 * r * math.tan(t / 2) - r * t for r, t in corners)


def check_waypoints(points, R, U, dt):
    P = WaypointParams(points=points, corner_radius=R, U=U)
    T_end = path_length(points, R) / U
    assert P.duration == pytest.approx(T_end, rel=1e-12)
    ts = np.arange(0.0, T_end, dt)
    ts = ts[ts < T_end * (1 - 1e-9)]
    out = series(Waypoints, P, ts)
    # speed U on legs and arcs: the rates and the distance travelled per step
    np.testing.assert_allclose(speed(out), U, rtol=1e-12)
    step = np.hypot(np.diff(out[:, 0]), np.diff(out[:, 1]))
    assert np.all(step <= U * dt * (1 + 1e-9))
    # each corner: at the arc's midpoint (arc length r|Δ|/2 after the trimmed leg) the path is
    # r (sec(Δ/2) − 1) from the corner point, and nowhere nearer along the adjacent half legs
    corners, L = corner_geometry(points, R)
    s = 0.0  # path length to the start of leg i
    for i, ((r, turn), c) in enumerate(zip(corners, np.asarray(points, float)[1:-1],
                                           strict=True)):
        cut = r * math.tan(turn / 2)
        t_mid = (s + L[i] - cut + r * turn / 2) / U
        s += L[i] - cut - cut + r * turn
        want = r * (1 / math.cos(turn / 2) - 1) if r > 0 else 0.0
        o = series(Waypoints, P, [t_mid])[0]
        assert math.hypot(o[0] - c[0], o[1] - c[1]) == pytest.approx(want, abs=1e-9 * (1 + s))
        near = np.abs(ts - t_mid) <= (r * turn / 2 + 0.5 * min(L[i], L[i + 1]) - cut) / U
        dist = np.hypot(out[near, 0] - c[0], out[near, 1] - c[1])
        if dist.size:  # (a near reversal leaves no sample near the corner)
            assert dist.min() >= want - 1e-9 and dist.min() == pytest.approx(want, abs=U * dt)
    # the first point at 0, the last one at length/U, then held with zero rates
    last = np.asarray(points[-1], float)
    np.testing.assert_allclose(out[0, :2], points[0], atol=1e-12)
    end = series(Waypoints, P, [T_end * (1 - 1e-12), T_end, T_end + 1.0, T_end + 1e3])
    np.testing.assert_allclose(end[:, :2], np.tile(last, (4, 1)), atol=1e-9 * (1 + T_end * U))
    np.testing.assert_allclose(end[2:, 3:], 0.0, atol=0)  # (at T_end itself: either)
    return P, out, ts


def test_waypoints_default_rectangle():
    P, out, ts = check_waypoints(WaypointParams().points, 3.0, 0.5, 0.01)
    # the closest distances by hand: r = 3, quarter turns
    assert path_length(P.points, 3.0) == pytest.approx(60.0 - 2 * (6.0 - 1.5 * math.pi))
    c = np.array([20.0, 0.0])
    assert np.hypot(*(out[:, :2] - c).T).min() == pytest.approx(3 * (math.sqrt(2) - 1), abs=1e-5)
    # yaw rate U/r on the arcs, 0 on the legs, nothing in between
    assert set(np.round(out[:, 5], 12)) == {0.0, round(0.5 / 3.0, 12)}


def test_waypoints_sharp_corners_pass_the_points_and_jump_the_heading():
    pts = ((0.0, 0.0), (10.0, 0.0), (10.0, 5.0), (0.0, 5.0), (0.0, 0.0))
    P, out, ts = check_waypoints(pts, 0.0, 0.5, 0.05)
    # each point at its cumulative length / U, heading turning there by the corner angle
    for t_c, pt, before, after in ((20.0, pts[1], 0.0, math.pi / 2),
                                   (30.0, pts[2], math.pi / 2, math.pi),
                                   (50.0, pts[3], math.pi, -math.pi / 2)):
        o = series(Waypoints, P, [t_c - 1e-6, t_c, t_c + 1e-6])
        np.testing.assert_allclose(o[1, :2], pt, atol=1e-12)
        assert abs(wrap(o[0, 2] - before)) < 1e-12 and abs(wrap(o[2, 2] - after)) < 1e-12
    np.testing.assert_allclose(out[:, 5], 0.0)


def test_waypoints_limit_the_radius_and_sharpen_reversals():
    # a 2 m leg between quarter turns: a 10 m radius is cut to 1 m (half the leg)
    pts = ((0.0, 0.0), (20.0, 0.0), (20.0, 2.0), (0.0, 2.0))
    P, out, _ = check_waypoints(pts, 10.0, 0.5, 0.005)
    assert np.abs(out[:, 5]).max() == pytest.approx(0.5 / 1.0)
    # a reversal cannot be rounded: the path goes to the point and back
    pts = ((0.0, 0.0), (10.0, 0.0), (3.0, 0.0))
    P, out, _ = check_waypoints(pts, 2.0, 1.0, 0.01)
    assert out[:, 0].max() == pytest.approx(10.0, abs=0.01)


@st.composite
def polylines(draw):
    n = draw(st.integers(2, 6))
    pts = [(0.0, 0.0)]
    for _ in range(n - 1):
        ang = draw(st.floats(-math.pi, math.pi))
        L = draw(st.floats(1.0, 15.0))
        pts.append((pts[-1][0] + L * math.cos(ang), pts[-1][1] + L * math.sin(ang)))
    return tuple(pts)


@FAST
@given(polylines(), st.sampled_from([0.0, 0.5, 2.0, 20.0]), st.floats(0.2, 2.0))
def test_waypoints_on_random_polylines(points, R, U):
    check_waypoints(points, R, U, dt=0.02 / U)


def test_waypoints_compile_once_for_any_number_of_points():
    for pts in (((0.0, 0.0), (1.0, 0.0)), ((0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (2.0, 3.0))):
        P = WaypointParams(points=pts)
        Waypoints.kernels["output"](0.5, Z, kp(Waypoints, P))
    assert len(waypoints_output.signatures) == 1


def test_waypoint_params_from_toml_lists_and_pickle():
    P = WaypointParams.from_dict({"points": [[0, 0], [3, 4], [3, 10]], "corner_radius": 1})
    assert P.points == ((0.0, 0.0), (3.0, 4.0), (3.0, 10.0))
    assert P == WaypointParams(points=((0, 0), (3, 4), (3, 10)), corner_radius=1.0)
    again = pickle.loads(pickle.dumps(P))
    assert again == P
    np.testing.assert_array_equal(kp(Waypoints, again)[1], kp(Waypoints, P)[1])
    assert Waypoints.initial(P) == pytest.approx((0.0, 0.0, math.atan2(4, 3)))


# ---------------------------------------------------------------------------------------- csv
def test_csv_interpolates_the_knots_exactly(tmp_path):
    rng = np.random.default_rng(1)
    t = np.cumsum(rng.uniform(0.2, 2.0, 12))
    x, y = rng.normal(0, 5, 12), rng.normal(0, 5, 12)
    P = CsvParams(path=write_csv(tmp_path / "r.csv", t, x, y))
    out = series(CsvTrajectory, P, t)
    np.testing.assert_allclose(out[:, 0], x, atol=1e-12)
    np.testing.assert_allclose(out[:, 1], y, atol=1e-12)


def test_csv_agrees_with_a_textbook_natural_spline(tmp_path):
    interp = pytest.importorskip("scipy.interpolate")
    rng = np.random.default_rng(2)
    t = np.cumsum(rng.uniform(0.1, 3.0, 9))
    x, y = rng.normal(0, 5, 9), rng.normal(0, 5, 9)
    P = CsvParams(path=write_csv(tmp_path / "r.csv", t, x, y))
    ts = np.linspace(t[0], t[-1], 777)
    out = series(CsvTrajectory, P, ts)
    for col, vals in ((0, x), (1, y)):
        s = interp.CubicSpline(t, vals, bc_type="natural")
        np.testing.assert_allclose(out[:, col], s(ts), atol=1e-10)
        np.testing.assert_allclose(out[:, col + 3], s(ts, 1), atol=1e-10)
    # three rows: one interior equation
    P = CsvParams(path=write_csv(tmp_path / "3.csv", [0, 1, 3], [0, 2, 1], [1, 1, 0]))
    s = interp.CubicSpline([0, 1, 3], [0, 2, 1], bc_type="natural")
    np.testing.assert_allclose(series(CsvTrajectory, P, ts / ts[-1] * 3)[:, 0], s(ts / ts[-1] * 3),
                               atol=1e-12)


def test_csv_of_a_circle_reproduces_it_between_the_knots(tmp_path):
    """A circle R = 10 m at 0.5 m/s sampled every 0.5 s: between the knots, 1e-7 m away from
    the ends (t in [10, 50] s) and 2e-3 m everywhere (the natural end conditions, y'' = 0,
    are not the circle's)."""
    P = CsvParams(path=circle_csv(tmp_path))
    ts = np.arange(0.25, 60.0, 0.5)  # midpoints
    out = series(CsvTrajectory, P, ts)
    th = 0.05 * ts
    err = np.hypot(out[:, 0] - 10 * np.cos(th), out[:, 1] - 10 * np.sin(th))
    inner = (ts > 10) & (ts < 50)
    assert err[inner].max() < 1e-7
    assert err.max() < 2e-3
    np.testing.assert_allclose(speed(out)[inner], 0.5, rtol=1e-6)
    np.testing.assert_allclose(wrap(out[inner, 2] - (th[inner] + np.pi / 2)), 0.0, atol=1e-6)
    np.testing.assert_allclose(out[inner, 5], 0.05, rtol=1e-4)


def test_csv_psi_column_is_interpolated_unwrapped(tmp_path):
    # heading through ±π: the unwrapped spline, returned wrapped
    P = CsvParams(path=circle_csv(tmp_path, psi=True, T=100.0))
    ts = np.arange(20.25, 80.0, 0.5)
    out = series(CsvTrajectory, P, ts)
    th = 0.05 * ts
    np.testing.assert_allclose(wrap(out[:, 2] - (th + np.pi / 2)), 0.0, atol=1e-7)
    assert np.all(np.abs(out[:, 2]) <= np.pi)
    np.testing.assert_allclose(out[:, 5], 0.05, rtol=1e-6)
    # a heading unrelated to the tangent is taken as given
    t = np.arange(6.0)
    path = write_csv(tmp_path / "h.csv", 0.1 * t**2, 0 * t, t, psi=t, header="psi, Y ,X,T")
    out = series(CsvTrajectory, CsvParams(path=path), t)  # columns by name
    np.testing.assert_allclose(out[:, 2], 0.1 * t**2, atol=1e-12)
    np.testing.assert_allclose(out[:, :2], np.c_[t, 0 * t], atol=1e-12)


def test_csv_holds_the_end_values_outside_its_times(tmp_path):
    t = np.array([2.0, 3.0, 5.0, 6.0])
    P = CsvParams(path=write_csv(tmp_path / "r.csv", t, [1.0, 2.0, 4.0, 4.5], [0.0, 1.0, 1.0, 3]))
    before, first = series(CsvTrajectory, P, [0.0, 2.0])
    after, last = series(CsvTrajectory, P, [100.0, 6.0])
    assert before[:3] == pytest.approx(first[:3]) and np.all(before[3:] == 0.0)
    assert after[:3] == pytest.approx(last[:3]) and np.all(after[3:] == 0.0)
    assert (first[0], last[1]) == (pytest.approx(1.0), pytest.approx(3.0))
    assert CsvTrajectory.initial(P) == pytest.approx(tuple(before[:3]))


def test_csv_relative_path_and_default_name(tmp_path, monkeypatch):
    circle_csv(tmp_path)
    (tmp_path / "circle.csv").rename(tmp_path / "reference.csv")
    monkeypatch.chdir(tmp_path)
    P = CsvParams()
    assert P.path == "reference.csv" and P == CsvParams.from_dict({"path": "reference.csv"})
    assert pickle.loads(pickle.dumps(P)) == P
    assert series(CsvTrajectory, P, [0.0])[0, 0] == pytest.approx(10.0)


# --------------------------------------------------------------------- rates, finite differences
def fd_check(comp, params, ts, h=1e-4, atol=2e-6, rtol=1e-5):
    p = kp(comp, params)
    f = comp.kernels["output"]
    for t in ts:
        o = np.array(f(float(t), Z, p))
        a = np.array(f(float(t) + h, Z, p))
        b = np.array(f(float(t) - h, Z, p))
        fd = np.array([(a[0] - b[0]) / (2 * h), (a[1] - b[1]) / (2 * h),
                       wrap(a[2] - b[2]) / (2 * h)])
        scale = np.abs(o[3:]).max()
        np.testing.assert_allclose(o[3:], fd, atol=atol * (1 + scale), rtol=rtol,
                                   err_msg=f"{comp.name} t={t}")


@FAST
@given(st.floats(-10, 10), st.floats(-10, 10), st.floats(-6, 6), st.floats(0, 3),
       st.floats(0, 100))
def test_line_rates(x0, y0, heading, U, t):
    fd_check(Line, LineParams(x0=x0, y0=y0, heading=heading, U=U), [t])


@FAST
@given(st.floats(1, 50), st.floats(0.1, 2.0), st.booleans(), st.floats(-6, 6), st.floats(0, 300))
def test_circle_rates(R, U, neg, phase0, t):
    fd_check(Circle, CircleParams(xc=1.0, yc=2.0, R=R, U=-U if neg else U, phase0=phase0), [t])


@FAST
@given(st.floats(-6, 6), st.floats(0.1, 2.0), st.floats(0, 10), st.floats(5, 100),
       st.floats(0, 300))
def test_sinusoid_rates(heading, U, A, lam, t):
    fd_check(SinusoidPath, SinusoidParams(heading=heading, U=U, A=A, wavelength=lam), [t])


@FAST
@given(st.floats(1, 50), st.floats(20, 500), st.floats(0, 1000))
def test_lemniscate_rates(a, T_p, t):
    fd_check(Lemniscate, LemniscateParams(xc=-1.0, yc=4.0, a=a, T_p=T_p), [t])


@pytest.mark.parametrize("R", [0.0, 3.0, 10.0])
def test_waypoint_rates_away_from_piece_ends(R):
    pts = ((0.0, 0.0), (20.0, 0.0), (25.0, 12.0), (5.0, 15.0), (-5.0, 2.0))
    P = WaypointParams(points=pts, corner_radius=R, U=0.8)
    starts = P.to_array().reshape(-1, 8)[:, 0]
    ts = np.linspace(0.0, P.duration + 5.0, 400)
    fd_check(Waypoints, P, away_from(ts, starts))


def test_csv_rates(tmp_path):
    """Away from the knots: there the spline's third derivative jumps, so ψ̇_d has a kink and
    its central difference an O(h) error (the ends: the rates jump to 0)."""
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.5, 2.0, 15))
    path = write_csv(tmp_path / "r.csv", t, np.cumsum(rng.normal(0, 1, 15)),
                     np.cumsum(rng.normal(0, 1, 15)))
    fd_check(CsvTrajectory, CsvParams(path=path), away_from(np.linspace(t[0] - 2, t[-1] + 2,
                                                                        300), t))
    path = circle_csv(tmp_path, psi=True, T=20.0)
    fd_check(CsvTrajectory, CsvParams(path=path),
             away_from(np.linspace(0.1, 19.9, 100), np.arange(0.0, 20.1, 0.5)))


# ------------------------------------------------------------------------------- the contract
def all_cases(tmp_path):
    yield Line, LineParams()
    yield Circle, CircleParams()
    yield Circle, CircleParams(U=-0.5)
    yield SinusoidPath, SinusoidParams()
    yield Lemniscate, LemniscateParams()
    yield Waypoints, WaypointParams()
    yield Waypoints, WaypointParams(points=((1.0, 2.0), (3.0, 2.0)), corner_radius=0.0)
    yield CsvTrajectory, CsvParams(path=circle_csv(tmp_path))
    yield CsvTrajectory, CsvParams(path=write_csv(tmp_path / "late.csv", [5, 6, 7], [0, 1, 3],
                                                  [2, 2, 2], [0, 0.5, 0.2]))


def test_kernels_return_finite_tuples_and_init_is_output_at_zero(tmp_path):
    for comp, P in all_cases(tmp_path):
        comp.check()
        assert comp.description and comp.source and comp.__doc__
        p = kp(comp, P)
        eta0 = comp.kernels["init"](p)
        assert isinstance(eta0, tuple) and len(eta0) == 3
        assert all(isinstance(v, float) and math.isfinite(v) for v in eta0)
        assert eta0 == comp.kernels["output"](0.0, eta0, p)[:3]
        assert comp.initial(P) == eta0  # Reference.initial goes through the same hook
        for t in (0.0, 0.37, 12.5, 1e4):
            out = comp.kernels["output"](t, (9.0, -9.0, 1.0), p)  # η_d is ignored
            assert out == comp.kernels["output"](t, Z, p)
            assert isinstance(out, tuple) and len(out) == 6, comp
            assert all(isinstance(v, float) and math.isfinite(v) for v in out), (comp, out)
            d = comp.kernels["rhs"](t, 1.0, 0.0, eta0, p)
            assert d == (0.0, 0.0, 0.0)


def test_every_numeric_field_has_a_range_unit_and_doc():
    for cls in (LineParams, CircleParams, SinusoidParams, LemniscateParams, WaypointParams):
        assert cls.section == "reference"
        for name in cls.field_names():
            m = cls.field_meta(name)
            assert m["doc"] and m["unit"], (cls, name)
            if m["kind"] is float:
                assert m["lo"] is not None and m["hi"] is not None, (cls, name)
    assert CsvParams.field_meta("path")["doc"]


# -------------------------------------------------------------------------------- validation
BAD = [
    (LineParams, {"U": -0.1}, "reference.U"),
    (LineParams, {"heading": math.nan}, "reference.heading"),
    (LineParams, {"x0": math.inf}, "reference.x0"),
    (CircleParams, {"R": 0.0}, "reference.R"),
    (CircleParams, {"U": 0.0}, "reference.U"),
    (CircleParams, {"U": 50.0}, "reference.U"),
    (CircleParams, {"phase0": "0"}, "reference.phase0"),
    (SinusoidParams, {"wavelength": 0.0}, "reference.wavelength"),
    (SinusoidParams, {"U": 0.0}, "reference.U"),
    (SinusoidParams, {"A": -1.0}, "reference.A"),
    (LemniscateParams, {"a": 0.0}, "reference.a"),
    (LemniscateParams, {"T_p": -1.0}, "reference.T_p"),
    (WaypointParams, {"points": ((0.0, 0.0),)}, "reference.points"),
    (WaypointParams, {"points": ()}, "reference.points"),
    (WaypointParams, {"points": 3.0}, "reference.points"),
    (WaypointParams, {"points": "abc"}, "reference.points"),
    (WaypointParams, {"points": ((0, 0), (1, 2, 3))}, "reference.points[1]"),
    (WaypointParams, {"points": ((0, 0), (1,))}, "reference.points[1]"),
    (WaypointParams, {"points": ((0, 0), (1, math.nan))}, "reference.points[1]"),
    (WaypointParams, {"points": ((0, 0), (1, math.inf))}, "reference.points[1]"),
    (WaypointParams, {"points": ((0, 0), ("1", 2))}, "reference.points[1]"),
    (WaypointParams, {"points": ((0, 0), "ab")}, "reference.points[1]"),
    (WaypointParams, {"points": ((0, 0), (True, 2))}, "reference.points[1]"),
    (WaypointParams, {"points": ((0, 0), (1, 1), (1.0, 1.0))}, "reference.points[2]"),
    (WaypointParams, {"corner_radius": -1.0}, "reference.corner_radius"),
    (WaypointParams, {"U": 0.0}, "reference.U"),
]


@pytest.mark.parametrize("cls, kwargs, field", BAD, ids=[f"{c.__name__}-{f}-{i}"
                                                        for i, (c, _, f) in enumerate(BAD)])
def test_bad_values_name_their_field(cls, kwargs, field):
    with pytest.raises(ConfigError) as e:
        cls(**kwargs)
    msg = str(e.value)
    assert msg.startswith(field + " = ") and "\n" not in msg, msg


CSV_BAD = {
    "missing": None,
    "two rows": "t,x,y\n0,0,0\n1,1,1\n",
    "header only": "t,x,y\n",
    "empty": "\n# nothing\n",
    "no y": "t,x,psi\n0,0,0\n1,1,1\n2,2,2\n",
    "no t, x": "time,y\n0,0\n1,1\n2,2\n",
    "t decreases": "t,x,y\n0,0,0\n2,1,1\n1,2,2\n",
    "t repeats": "t,x,y\n0,0,0\n1,1,1\n1,2,2\n",
    "nan": "t,x,y\n0,0,0\n1,nan,1\n2,2,2\n",
    "inf": "t,x,y\n0,0,0\n1,1,1\n2,2,-inf\n",
    "nan psi": "t,x,y,psi\n0,0,0,0\n1,1,1,NaN\n2,2,2,0\n",
    "not a number": "t,x,y\n0,0,0\n1,one,1\n2,2,2\n",
    "short row": "t,x,y\n0,0,0\n1,1\n2,2,2\n",
}


@pytest.mark.parametrize("case", list(CSV_BAD))
def test_bad_csv_names_the_path(tmp_path, case):
    path = tmp_path / "bad.csv"
    if CSV_BAD[case] is not None:
        path.write_text(CSV_BAD[case])
    with pytest.raises(ConfigError) as e:
        CsvParams(path=str(path))
    msg = str(e.value)
    assert msg.startswith("reference.path = ") and "\n" not in msg, msg
    assert e.value.path == "reference.path" and e.value.value == str(path)


def test_csv_path_must_be_a_nonempty_string(tmp_path):
    for bad in ("", 3, str(tmp_path)):  # a directory is no file
        with pytest.raises(ConfigError, match=r"^reference\.path = "):
            CsvParams(path=bad)


def test_csv_comments_blank_lines_and_extra_columns_are_skipped(tmp_path):
    path = tmp_path / "ok.csv"
    path.write_text("# made by hand\n\nt,x,y,speed\n0,0,0,9\n\n1,1,0,9\n# mid\n2,2,0,9\n")
    out = series(CsvTrajectory, CsvParams(path=str(path)), [0.5, 1.5])
    np.testing.assert_allclose(out[:, :2], [[0.5, 0.0], [1.5, 0.0]], atol=1e-12)
