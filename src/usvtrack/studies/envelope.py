"""Is a scenario's reference one its vessel can follow? The vessel's envelope against what the
reference asks (docs/benchmark.md, "Inside each vessel's envelope").

The **envelope** of the scenario's vessel, with its own parameters, under its force limits
(:meth:`usvtrack.Scenario.command_limits`: the actuator's, else the thrusters'):

* ``u_max``: the top steady surge speed, ``d11(u_max) u_max = τ_u,max``, from the model's own
  damping (:func:`usvtrack.control.hull.top_rate`);
* ``a_ahead = τ_u,max/m11``: the largest surge acceleration from rest; ``a_brake = d11(V) V/m11``
  at the reference's top speed ``V``: the deceleration of coasting with no thrust at all (a
  lower bound of what braking gives: astern thrust adds to it);
* ``r_turn``: the steady turning rate at the reference's top speed under the largest yaw moment,
  measured by the turning-circle manoeuvre (:mod:`usvtrack.studies.manoeuvre`: the surge force
  that holds the speed, then the moment), ``2 V_s/D_s`` from its steady diameter and speed;
* ``stop``: the distance the vessel runs from the reference's top speed with full astern from
  the first sample (open loop, the scenario's own thrusters and actuator, no disturbance): what
  a dead stop of the reference costs at the least.

A vessel without force limits (the paper's, the supply vessel) has an unbounded envelope.
What the **reference** asks, sampled every ``dt`` over the scenario's horizon: its top speed
over ground ``V = max |ṗ_d|``, its top turning rate ``max |ψ̇_d|``, and its largest gain and
loss of speed per second (a dead stop from 1.5 m/s shows as 1.5/dt). The reference is inside
the envelope when ``V ≤ u_max``, ``|ψ̇_d| ≤ r_turn``, its speed gains ``≤ a_ahead`` and its
speed losses ``≤ a_brake``: each demand a vessel holding the reference could meet in steady
motion. The prescribed bound is stated relative to the hull: ``b0/L``, ``b_inf/L`` and the
bound's time constant ``1/l`` in the time the hull needs to travel its length at top speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..control.hull import damping_along, top_rate
from ..sim.simulate import simulate
from .manoeuvre import scenario as manoeuvre_scenario
from .manoeuvre import turning_numbers

__all__ = ["Envelope", "Demand", "envelope", "demand", "check", "report"]


@dataclass(frozen=True)
class Envelope:
    """What the vessel can do (the module docstring); ``inf`` where it has no limit."""

    u_max: float
    a_ahead: float
    a_brake: float
    r_turn: float
    length: float
    stop: float


@dataclass(frozen=True)
class Demand:
    """What the reference asks over the horizon (the module docstring)."""

    V: float  #: top speed over ground
    r: float  #: top |ψ̇_d|
    gain: float  #: largest speed gain per second
    loss: float  #: largest speed loss per second
    loss_at: float  #: when the largest loss happens (nan: the speed never falls)


def demand(s: Any, dt: float = 0.05) -> Demand:
    """The reference's demands over ``[0, T]``, sampled every ``dt``."""
    ref = s.component("reference")
    pr = ref.kernel_params(s.reference, s)
    out = ref.kernel("output")
    t = np.arange(0.0, s.simulation.T + 0.5 * dt, dt)
    rows = np.array([out(float(tk), s.eta_d0, pr) for tk in t])
    V = np.hypot(rows[:, 3], rows[:, 4])
    dV = np.diff(V) / dt
    k = int(np.argmin(dV)) if dV.size else 0
    gain = _tiny(float(dV.max())) if dV.size else 0.0
    loss = _tiny(float(-dV.min())) if dV.size else 0.0
    return Demand(float(V.max()), float(np.abs(rows[:, 5]).max()), gain, loss,
                  float(t[k + 1]) if loss > 0.0 else math.nan)


def _tiny(x: float) -> float:
    """``x``, or 0 where it is below rounding (a constant speed differenced) or negative."""
    return x if x > 1e-9 else 0.0


def envelope(s: Any, V: float) -> Envelope:
    """The envelope of scenario ``s``'s vessel, turning and braking at speed ``V``."""
    vessel, vp = s.component("vessel"), s.vessel
    L = float(vessel.length or 1.0)
    tau_u, tau_r = s.command_limits()
    m11 = float(vessel.mass_matrix(vp)[0, 0])
    d11 = damping_along(s, 0)
    u_max = a_ahead = a_brake = r_turn = math.inf
    stop = 0.0
    if tau_u is not None:
        u_max = top_rate(tau_u, d11)
        a_ahead = tau_u / m11
        a_brake = d11(V) * V / m11
        stop = stopping_distance(s, V)
    if tau_r is not None and V > 0.0:
        r_turn = turning_rate(s, V, tau_r)
    return Envelope(u_max, a_ahead, a_brake, r_turn, L, stop)


def stopping_distance(s: Any, V: float, T: float = 30.0) -> float:
    """How far scenario ``s``'s vessel runs from speed ``V`` (heading 0, at rest otherwise)
    with full astern from the first sample: the commanded surge force far beyond every limit,
    through the scenario's own actuator and thrusters; no disturbance."""
    tau_u, _ = s.command_limits()
    m = s.set_all([("controller.name", "open-loop"), ("controller.tau_u", -100.0 * tau_u),
                   ("controller.tau_r", 0.0), ("disturbance.kind", "none"),
                   ("initial.x", 0.0), ("initial.y", 0.0), ("initial.psi", 0.0),
                   ("initial.u", V), ("initial.v", 0.0), ("initial.r", 0.0),
                   ("simulation.T", T)])
    res = simulate(m)
    i = np.flatnonzero(res["u"] <= 0.0)
    return float(res["x"][i[0]]) if i.size else math.inf


def turning_rate(s: Any, V: float, tau_r: float) -> float:
    """The steady turning rate of ``s``'s vessel (its own parameters) at speed ``V`` under the
    yaw moment ``tau_r`` (the turning-circle manoeuvre)."""
    m = manoeuvre_scenario(s.component_name("vessel"), "turning-circle", speed=V, tau_r=tau_r,
                           params=s.vessel)
    nums = turning_numbers(simulate(m))
    if nums["steady_diameter"] is None:
        return math.nan
    return 2.0 * nums["steady_speed"] / nums["steady_diameter"]


def check(s: Any, dt: float = 0.05) -> dict[str, Any]:
    """The envelope, the demands and their verdicts for scenario ``s``: ``inside`` is True when
    every demand is within the envelope; ``outside`` lists the ones that are not."""
    d = demand(s, dt)
    e = envelope(s, d.V)
    perf = s.performance
    tests = {"speed": (d.V, e.u_max), "turn rate": (d.r, e.r_turn),
             "acceleration": (d.gain, e.a_ahead), "deceleration": (d.loss, e.a_brake)}
    outside = [name for name, (ask, can) in tests.items() if not ask <= can]
    L, time_L = e.length, e.length / e.u_max if math.isfinite(e.u_max) else math.nan
    return {"scenario": s.name, "vessel": s.component_name("vessel"),
            "units": {q: s.component("vessel").unit(q) for q in ("length", "speed", "rate")},
            "envelope": e, "demand": d, "outside": outside,
            "inside": not outside, "b0_per_L": perf.b0 / L, "b_inf_per_L": perf.b_inf / L,
            "bound_time_per_L_time": (1.0 / perf.l) / time_L if perf.l > 0 else math.inf}


def report(c: dict[str, Any]) -> str:
    """What :func:`check` found, as lines for a terminal."""
    e, d, u = c["envelope"], c["demand"], c["units"]
    acc = u["speed"] + "²"
    verdict = "inside" if c["inside"] else "outside (" + ", ".join(c["outside"]) + ")"

    def can(x: float, unit: str) -> str:
        return "no force limit" if not math.isfinite(x) else f"{x:.4g} {unit}"

    at = f" at t = {d.loss_at:.4g} s" if math.isfinite(d.loss_at) else ""
    lines = [f"{c['scenario']} (vessel {c['vessel']}, L = {e.length:g} {u['length']}): the "
             f"reference is {verdict} the vessel's envelope",
             f"  speed         {d.V:.4g} {u['speed']}; top steady speed {can(e.u_max, u['speed'])}",
             f"  turning rate  {d.r:.4g} {u['rate']}; steady turn at that speed "
             f"{can(e.r_turn, u['rate'])}",
             f"  speed gain    {d.gain:.4g} {acc}; from rest {can(e.a_ahead, acc)}",
             f"  speed loss    {d.loss:.4g} {acc}{at}; coasting {can(e.a_brake, acc)}"]
    if e.stop:
        lines.append(f"  full astern from {d.V:.4g} {u['speed']} stops in {e.stop:.4g} "
                     f"{u['length']}")
    ratio = c["bound_time_per_L_time"]
    lines.append(f"  bound         b0 = {c['b0_per_L']:.4g} L, b_inf = {c['b_inf_per_L']:.4g} L"
                 + (f", 1/l = {ratio:.4g} L/u_max" if math.isfinite(ratio) else ""))
    return "\n".join(lines)
