"""Inside each vessel's envelope (usvtrack.studies.envelope, docs/benchmark.md): the waypoint
reference's braking stop against its closed form, the envelope's numbers against the model,
and every benchmark scenario of the standard suite inside its vessel's envelope."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usvtrack import ConfigError
from usvtrack.config import preset
from usvtrack.studies.benchmark import load_suite
from usvtrack.studies.envelope import check, demand, envelope


def _ref(s, t):
    ref = s.component("reference")
    return ref.kernel("output")(float(t), s.eta_d0, ref.kernel_params(s.reference, s))


def test_braking_stop_closed_form():
    """decel = a: the last 1.5²/(2a) m of the last leg at speed 1.5 − a τ, position
    1.5 τ − a τ²/2 from where braking starts, at rest on the last point U/a later."""
    a = 0.2
    plain = preset("otter-waypoints-gauss-markov")
    s = plain.set("reference.decel", a)
    U, (x_end, y_end) = s.reference.U, s.reference.points[-1]
    t_stop = plain.reference.duration + U / (2 * a)  # the extra time a braking stop takes
    assert s.reference.duration == pytest.approx(t_stop)
    t_b = t_stop - U / a
    for tau in (0.0, 1.0, 3.7, U / a):
        x, y, psi, xd, yd, r = _ref(s, t_b + tau)
        back = U * U / (2 * a) - (U * tau - 0.5 * a * tau * tau)  # still to go to the point
        assert (x, y) == pytest.approx((x_end + back, y_end), abs=1e-9)  # the last leg runs -x
        assert (xd, yd) == pytest.approx((-(U - a * tau), 0.0), abs=1e-9)
        assert psi == pytest.approx(math.pi) and r == 0.0
    assert _ref(s, t_stop + 5.0)[:2] == pytest.approx((x_end, y_end))
    for t in (0.0, 20.0, 50.0, t_b - 0.1):  # before braking: the plain route, to the bit
        assert _ref(s, t) == _ref(plain, t)
    # continuous position across the hand-over to the brake piece and to the hold
    for t in (t_b, t_stop):
        assert _ref(s, t - 1e-7)[:2] == pytest.approx(_ref(s, t + 1e-7)[:2], abs=1e-6)


def test_braking_longer_than_the_last_leg_is_refused():
    with pytest.raises(ConfigError, match="reference.decel") as err:
        preset("otter-waypoints-gauss-markov").set("reference.decel", 0.01)
    assert "last leg is 52 m" in str(err.value)


def test_envelope_numbers():
    """CyberShip II: the top speed and the coasting deceleration from its damping; the turning
    rate from the manoeuvre, slower than the yaw loop's r_max (the hull also sways in a turn)."""
    s = preset("cs2-circle")
    p = s.vessel
    e = envelope(s, 0.2)
    roots = np.roots([p.X_uuu, p.X_uu, p.X_u, -s.command_limits()[0]])
    assert e.u_max == pytest.approx(max(x.real for x in roots if abs(x.imag) < 1e-12))
    d11 = p.X_u + p.X_uu * 0.2 + p.X_uuu * 0.04
    m11 = float(s.component("vessel").mass_matrix(p)[0, 0])
    assert e.a_brake == pytest.approx(d11 * 0.2 / m11)
    assert e.a_ahead == pytest.approx(s.command_limits()[0] / m11)
    assert 0.1 < e.r_turn < 0.3445  # 0.3445 rad/s: d33(r) r at the yaw limit, no sway
    free = envelope(preset("paper-I"), 0.5)
    assert math.isinf(free.u_max) and math.isinf(free.r_turn)


def test_demand_sees_the_dead_stop():
    d = demand(preset("otter-waypoints-gauss-markov"), dt=0.05)
    assert d.loss == pytest.approx(1.5 / 0.05) and d.loss_at == pytest.approx(102.1, abs=0.06)
    assert d.V == pytest.approx(1.5) and d.r == pytest.approx(1.5 / 8.0)  # 8 m corners


def test_a_reference_too_fast_is_outside():
    s = preset("cs2-circle").set("reference.U", 1.2)  # above CyberShip II's 1.0 m/s
    assert set(check(s)["outside"]) >= {"speed"}
    assert check(preset("otter-waypoints-gauss-markov"))["outside"] == ["deceleration"]


def test_every_benchmark_scenario_is_inside_its_envelope():
    suite = load_suite("standard")
    decided = 0
    for spec in suite.of_role("test"):
        c = check(suite.scenario_of(spec))
        assert c["inside"], (spec.name, c["outside"], c["demand"], c["envelope"])
        decided += 1
    assert decided >= 16


def test_stopping_distance_closed_form():
    """The Otter, linear surge damping X_u, full astern 2 thrust_min: with a shaft that follows
    at once (T_n = 1e-4 s) the distance is m11/X_u (V − T/X_u ln(1 + X_u V/T)); the real shaft
    (0.1 s) adds at most V times twice its time constant."""
    from usvtrack.studies.envelope import stopping_distance

    s = preset("otter-waypoints-gauss-markov")
    V, X_u, T = 1.5, s.vessel.X_u, 2 * s.thruster.thrust_min
    m11 = float(s.component("vessel").mass_matrix(s.vessel)[0, 0])
    closed = m11 / X_u * (V - T / X_u * math.log(1 + X_u * V / T))
    fast = stopping_distance(s.set("thruster.T_n", 1e-4), V)
    assert fast == pytest.approx(closed, abs=V * 2e-3)
    real = stopping_distance(s, V)
    assert closed < real < closed + V * 2 * s.thruster.T_n
    assert envelope(s, V).stop == real


def test_the_command_line(tmp_path):
    """`usvtrack envelope`: a report, exit 1 outside, 0 inside; bad input one line, exit 2."""
    import subprocess
    import sys

    def cli(*args):
        return subprocess.run([sys.executable, "-m", "usvtrack", "envelope", *args],
                              capture_output=True, text=True, timeout=600, cwd=tmp_path)

    out = cli("otter-waypoints-gauss-markov")
    assert out.returncode == 1, out.stderr
    assert "outside (deceleration)" in out.stdout and "30 m/s² at t = 102.1 s" in out.stdout
    assert "stops in 0.5734 m" in out.stdout
    inside = cli("paper-I")
    assert inside.returncode == 0 and "inside" in inside.stdout
    for bad in (("nosuch.toml",), ("cs2-circle", "--dt", "0")):
        r = cli(*bad)
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
        assert "Traceback" not in r.stderr
    assert list(tmp_path.iterdir()) == []  # nothing made
