"""Is the prescribed bound achievable at all? The feasibility oracle (docs/feasibility.md).

``usvtrack feasibility SCENARIO --out DIR`` answers for one scenario, with one of three
verdicts, each with its evidence:

* ``feasible`` — a **witness**: an input sequence that keeps ``R_e(t) < b1(t)`` on the whole
  horizon, found by optimal control and then *replayed through the normal simulator* (the
  scenario's own actuator, quantizers, link and thrusters, its RK4 at ``Ts``) with the
  ``replay`` controller. Only the replay decides: the verdict is ``feasible`` if the replay
  ends ``ok`` with ``max R_n < 1``. ``DIR/witness.toml`` is that scenario, runnable alone.
* ``infeasible`` — a **proof** that no admissible input keeps the bound: the speed-envelope
  certificate (:func:`speed_envelope`, :func:`impulse_envelope`, :func:`reach`,
  :func:`certificate`): the vessel cannot be faster over ground than its energy (and, for a
  hull of Kirchhoff's form, its translational impulse) allows, nor gather speed faster than
  its net power (impulse rate) allows, and the reference gets away from the start by more
  than that plus the bound, ``|p_d(t) − p(0)| − reach(t) > b1(t)`` at some ``t``.
* ``undecided`` — neither: the optimiser found no input whose replay keeps the bound, and no
  certificate applies.

The optimal-control problem (:func:`solve`) is a direct multiple-shooting NLP (Bock & Plitt
1984) solved by IPOPT (Wächter & Biegler 2006) through CasADi (Andersson et al. 2019): the
command ``c_k = (τ_u, τ_r)`` held over each interval of the grid, the state at each node, the
scenario's vessel model (:func:`usvtrack.models.symbolic.vessel_function`: its compiled
``rhs`` run on symbols) integrated by RK4 over ``SUBSTEPS`` substeps per interval, the
thrusters' settled allocation with its limits, the actuator's box and rate limits, the realised
disturbance (forces and current, :func:`world`), and the path constraint ``R_e ≤ (1 − margin)
b1`` at every substep. The objective, ``mean (R_e/b1)²`` plus a small penalty on the change
of the command, puts the witness in the middle of the funnel, where the approximations of the
NLP (below) are least likely to push its replay out of it. The replay's force error
(applied − planned: quantization, shaft lags, lost packets) is fed back as a known input
error into the next solve, warm started, for up to ``rounds`` rounds. If no replay keeps the
bound, the same rounds are run with a *robust* plan (:data:`ROBUST`): 30 % of every limit
left to the feedback, no faster over ground than the reference needs, followed more tightly.
"""

from __future__ import annotations

import functools
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..core.params import ConfigError

__all__ = ["World", "world", "speed_envelope", "impulse_envelope", "reach", "certificate", "proof",
           "solve", "replay_scenario", "feasibility", "check_options", "verdict_key",
           "cached_verdict", "verdict_at", "MARGIN", "INTERVALS", "SUBSTEPS", "ROUNDS",
           "PlanKind", "PLAN_KINDS"]

#: default relative margin of the path constraint: R_e ≤ (1 − MARGIN) b1 in the NLP
MARGIN = 0.1
#: intervals of the default grid over the horizon (the grid is rounded up to a multiple of
#: 2 SUBSTEPS Ts, so that every RK4 stage falls on a control sample)
INTERVALS = 300
#: RK4 substeps per grid interval
SUBSTEPS = 4
#: solve–track–replay rounds at most (the replay's force error fed into the next solve)
ROUNDS = 3
#: weight of the change of the command (normalised by its scale) in the objective
SMOOTH = 1e-3
#: weight of the command itself (normalised) in the objective
EFFORT = 1e-5
#: the share of the bound (and of each state's scale) the tracking LQR trades for a whole
#: command scale (:func:`tvlqr`)
TRACK_SHARE = 0.05


@dataclass(frozen=True)
class PlanKind:
    """How a plan is made and followed (docs/feasibility.md, "Two kinds of plan").

    ``headroom``: the share of each command limit and actuator range the plan leaves unused,
    for the tracking feedback and the chain's errors; ``relative_speed``: the weight of the
    squared velocity over ground relative to the reference's (per the reference's speed
    scale, squared) in the objective; ``track_share``: :data:`TRACK_SHARE` of its tracking LQR.
    """

    name: str
    headroom: float
    relative_speed: float
    track_share: float


#: the plan of the optimum: the whole of the limits, the middle of the funnel
NOMINAL = PlanKind("nominal", 0.0, 0.0, TRACK_SHARE)
#: tried when no nominal plan's replay keeps the bound: 30 % of every limit left to the
#: feedback, no faster over ground than the reference needs, followed 5× more tightly. Measured
#: on the stress study's `actuator` family (docs/feasibility.md): a plan that uses the whole
#: yaw moment, or races at the unstable speeds the funnel's middle asks for, is lost by its
#: replay behind a quantizer whose highest level lies 11 % under the limit
ROBUST = PlanKind("robust", 0.3, 1.0, 0.01)
#: the kinds :func:`feasibility` tries, in order, each for up to ``rounds`` rounds
PLAN_KINDS = (NOMINAL, ROBUST)
#: IPOPT's options (https://coin-or.github.io/Ipopt/OPTIONS.html)
IPOPT = {"max_iter": 500, "print_level": 0, "sb": "yes", "tol": 1e-6, "acceptable_tol": 1e-4,
         "mu_strategy": "adaptive"}
#: directions of the speed-envelope search (a Fibonacci sphere)
DIRECTIONS = 4000
#: the radii sampled along every ray of the envelopes' searches (:func:`_rays`)
RADII = np.geomspace(1e-4, 1e4, 161)
#: directions of the impulse envelope's search (a circle in the (u, v) plane)
IMPULSE_DIRECTIONS = 3600
#: the envelope's largest energy and net power are raised by this factor: the search samples
#: directions (:func:`speed_envelope`)
ENVELOPE_SAFETY = 1.05


@dataclass(frozen=True)
class World:
    """What the scenario does whatever the vessel does, sampled every half substep: the
    reference ``(x_d, y_d, ψ_d)``, the disturbance's body-frame forces ``tau_w`` (n×3) and the
    earth-frame current (n×2), and the bound ``b1``, at the times ``t``."""

    t: np.ndarray
    x_d: np.ndarray
    y_d: np.ndarray
    psi_d: np.ndarray
    tau_w: np.ndarray
    current: np.ndarray
    b1: np.ndarray


def _samples(scenario: Any, seconds: float, what: str) -> int:
    """``seconds`` as a whole number of control samples, or a ConfigError at ``what``."""
    Ts = scenario.simulation.Ts
    n = round(seconds / Ts)
    if n < 1 or abs(n * Ts - seconds) > 1e-9 * max(1.0, seconds):
        raise ConfigError(what, seconds, f"must be a positive multiple of simulation.Ts = {Ts:g}")
    return n


def check_options(scenario: Any, horizon: float | None, grid: float | None,
                  margin: float = MARGIN) -> tuple[float, float, int]:
    """``(horizon, grid, intervals)`` validated, and the scenario's vessel and thrusters
    differentiable (bad input: one ConfigError naming the option or the component). The grid
    must be a multiple of ``2 SUBSTEPS Ts``; the default is the smallest such multiple with at
    most :data:`INTERVALS` intervals over the horizon."""
    from ..models.symbolic import allocation_of, vessel_function

    vessel_function(scenario.component("vessel"), scenario.vessel)
    allocation_of(scenario.component("thruster"), scenario.thruster)
    Ts = scenario.simulation.Ts
    horizon = scenario.simulation.T if horizon is None else float(horizon)
    if not (horizon > 0 and math.isfinite(horizon)):
        raise ConfigError("--horizon", horizon, "must be a number > 0")
    n_h = _samples(scenario, horizon, "--horizon")
    unit = 2 * SUBSTEPS
    if grid is None:
        g = unit * max(1, math.ceil(n_h / (INTERVALS * unit)))
    else:
        g = _samples(scenario, float(grid), "--grid")
        if g % unit:
            raise ConfigError("--grid", grid, f"must be a multiple of {unit} Ts = {unit * Ts:g} s "
                              f"({SUBSTEPS} RK4 substeps, each on whole samples)")
    if g > n_h:
        raise ConfigError("--grid", g * Ts, f"must be at most the horizon {horizon:g} s")
    if not 0.0 <= margin < 1.0:
        raise ConfigError("--margin", margin, "must be a number >= 0 and < 1")
    return horizon, g * Ts, math.ceil(n_h / g)


def _open_loop(scenario: Any, T: float) -> Any:
    """The scenario with no command (the world without the law) over ``T``."""
    return scenario.set_all([("controller.name", "open-loop"), ("controller.tau_u", 0.0),
                             ("controller.tau_r", 0.0), ("simulation.T", T)])


def world(scenario: Any, grid: float, intervals: int) -> World:
    """The reference, disturbance and bound every half substep over ``intervals · grid``: the
    simulator's own, recorded from a run with no command (they do not depend on the vessel:
    a disturbance's forces are in the body axes and its state advances with time alone)."""
    from ..sim.simulate import simulate

    Ts = scenario.simulation.Ts
    every = round(grid / (2 * SUBSTEPS) / Ts)
    T = intervals * grid
    r = simulate(_open_loop(scenario, T), log_every=every)
    n = 2 * SUBSTEPS * intervals + 1
    if len(r) < n:
        raise RuntimeError(f"the run without command ended at t = {r.t[-1]:g} s: {r.message}")
    cur = (np.stack([r["V_cx"][:n], r["V_cy"][:n]], axis=1) if "V_cx" in r
           else np.zeros((n, 2)))
    tau_w = np.stack([r[k][:n] for k in ("tau_wu", "tau_wv", "tau_wr")], axis=1)
    return World(r.t[:n].copy(), r["x_d"][:n].copy(), r["y_d"][:n].copy(),
                 np.unwrap(r["psi_d"][:n]), tau_w, cur, r["b1"][:n].copy())


# --- the speed envelope ------------------------------------------------------------------------

def _fibonacci(n: int) -> np.ndarray:
    """``n`` directions spread evenly on the unit sphere."""
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    rho = np.sqrt(1.0 - z * z)
    phi = np.pi * (1.0 + 5.0**0.5) * i
    return np.stack([rho * np.cos(phi), rho * np.sin(phi), z], axis=1)


@dataclass(frozen=True)
class _Hull:
    """What both envelopes read off the model: the inertia ``M``, the largest force on each
    axis ``F`` (the thrusters' through ``|G|`` times the command limits, plus the
    disturbance's), the state's rates with no force (:meth:`free`), the initial velocity
    relative to the current ``nu0`` and the current's speed ``Vc``."""

    M: np.ndarray
    F: np.ndarray
    f: Any
    nu0: np.ndarray
    Vc: float
    L: float

    def free(self, nu: np.ndarray) -> np.ndarray:
        """``ν̇`` at ``τ = 0`` for each column of ``nu`` (3×k)."""
        k = nu.shape[1]
        x = np.vstack([np.zeros((3, k)), nu])
        return np.asarray(self.f(x, np.zeros((3, k)), np.zeros((2, k))))[3:]


def _hull(scenario: Any, tau_w_max: np.ndarray, current: np.ndarray) -> _Hull | str:
    """The scenario's :class:`_Hull`, or why no envelope applies (a command without a limit, a
    current that varies in time: the arguments need both)."""
    from ..models.symbolic import allocation_of, vessel_function

    V = scenario.component("vessel")
    lim = scenario.command_limits()
    if any(v is None for v in lim):
        return "a command has no limit"
    if np.ptp(current, axis=0).max() > 1e-12:
        return "the current varies in time"
    G, *_ = allocation_of(scenario.component("thruster"), scenario.thruster)
    x0 = scenario.initial
    c, sn = math.cos(x0.psi), math.sin(x0.psi)
    uc, vc = c * current[0, 0] + sn * current[0, 1], c * current[0, 1] - sn * current[0, 0]
    return _Hull(M=np.asarray(V.mass_matrix(scenario.vessel), dtype=float),
                 F=np.abs(G) @ np.array(lim, dtype=float) + np.asarray(tau_w_max, dtype=float),
                 f=vessel_function(V, scenario.vessel),
                 nu0=np.array([x0.u - uc, x0.v - vc, x0.r]), Vc=float(np.hypot(*current[0])),
                 L=float(getattr(V, "length", 1.0) or 1.0))


def speed_envelope(scenario: Any, tau_w_max: np.ndarray, current: np.ndarray) -> dict[str, Any]:
    """How fast the vessel can be over ground, at most, from its initial state, with its forces
    inside their limits, the disturbance's at most ``tau_w_max`` per axis and a constant
    earth-frame ``current``: the largest speed ``V_max``, and how soon it can get there.

    With ``E = ½ ν_rᵀ M ν_r`` and ``C`` skew-symmetric, ``Ė = ν_rᵀ τ − P_d(ν_r)`` where
    ``P_d(ν) = νᵀ D(ν) ν = −νᵀ M ν̇(ν, τ = 0)`` is the power the damping dissipates, read from
    the model itself, and ``ν_rᵀ τ ≤ P_in(ν_r) = Σ_i |ν_i| F_i`` (``F_i`` the largest force on
    axis i, the thrusters' and the disturbance's). So

    * wherever ``P_d > P_in``, E decreases: E never exceeds ``E_max = max(E(0), E*)``, ``E*``
      the largest E on ``{P_d ≤ P_in}``;
    * everywhere ``Ė ≤ P_max = max_ν (P_in − P_d)``: ``E(t) ≤ E(0) + P_max t``.

    Both are found along :data:`DIRECTIONS` rays and raised by :data:`ENVELOPE_SAFETY` (the
    rays sample the space). The speed over ground is at most ``√(2E/λ) + |V_c|``, λ the least
    eigenvalue of the (u, v) block of M with r eliminated. None where a force has no limit or
    the current varies: the argument needs both."""
    h = _hull(scenario, tau_w_max, current)
    if isinstance(h, str):
        return {"V_max": None, "why": h}
    M, F, L = h.M, h.F, h.L

    def net(nu: np.ndarray) -> np.ndarray:  # P_in − P_d of each column of nu (3, k)
        return np.abs(nu).T @ F + np.einsum("ik,ij,jk->k", nu, M, h.free(nu))

    dirs = _fibonacci(DIRECTIONS) * np.array([1.0, 1.0, 1.0 / L])
    dirs /= np.linalg.norm(dirs * np.array([1.0, 1.0, L]), axis=1)[:, None]
    # the largest net power, and the largest E where P_d = P_in, along each ray
    P_max, E_star = _rays(net, dirs, lambda nb: 0.5 * np.einsum("ni,ij,nj->n", nb, M, nb))
    E0 = 0.5 * h.nu0 @ M @ h.nu0
    S = M[:2, :2] - np.outer(M[:2, 2], M[2, :2]) / M[2, 2]
    lam = float(np.linalg.eigvalsh(S)[0])
    E_max = ENVELOPE_SAFETY * max(E0, E_star)
    return {"V_max": math.sqrt(2.0 * E_max / lam) + h.Vc, "E_max": E_max, "E_star": E_star,
            "E0": E0, "P_max": ENVELOPE_SAFETY * P_max, "lambda_uv": lam, "F_max": F.tolist(),
            "current": h.Vc, "directions": DIRECTIONS, "safety": ENVELOPE_SAFETY}


def _rays(net, dirs: np.ndarray, weight) -> tuple[float, float]:
    """Along each ray ``s d`` of ``dirs`` (n×k): the largest of ``net`` (a function of the
    columns of a k×m array), refined between the best point's neighbours, and the largest
    ``weight`` at the last crossing of ``net = 0`` (bisected 40 times) among the rays that have
    one (:func:`speed_envelope`, :func:`impulse_envelope`)."""
    s = RADII
    n, k = len(dirs), len(s)
    g = net((dirs[:, :, None] * s[None, None, :]).transpose(1, 0, 2).reshape(dirs.shape[1], -1))
    g = g.reshape(n, k)
    j = np.argmax(g, axis=1)
    fine = np.linspace(s[np.maximum(j - 1, 0)], s[np.minimum(j + 1, k - 1)], 65, axis=1)
    top = float(np.max(net((dirs[:, :, None] * fine[:, None, :]).transpose(1, 0, 2)
                           .reshape(dirs.shape[1], -1))))
    has = (g >= 0.0).any(axis=1)
    last = k - 1 - np.argmax((g >= 0.0)[:, ::-1], axis=1)
    a, b = s[last], s[np.minimum(last + 1, k - 1)]
    for _ in range(40):
        m = 0.5 * (a + b)
        up = net((dirs * m[:, None]).T) >= 0.0
        a, b = np.where(up, m, a), np.where(up, b, m)
    w = weight(dirs * b[:, None])
    return top, float(np.max(w[has])) if has.any() else 0.0


def impulse_envelope(scenario: Any, tau_w_max: np.ndarray, current: np.ndarray,
                     ) -> dict[str, Any]:
    """A second speed bound, from the hull's translational impulse ``p = M_t ν_t`` (``M_t``
    the (u, v) block of M; ν relative to the current), for models whose (u, v) rows have
    Kirchhoff's form: ``ṗ + r × p = τ_t − d_t(u, v)``, the Coriolis terms only turning ``p``
    and the damping ``d_t`` free of r (checked numerically on the model itself; the paper's
    vessel has it, ``m11 u̇ − m22 v r = X − d_u(u) u``). In the earth frame ``P = R(ψ) p``
    then obeys ``Ṗ = R(ψ)(τ_t − d_t)``: the yaw moment and the yaw rate do not enter, so,
    unlike the energy of :func:`speed_envelope`, no yaw power feeds the bound. With ``W =
    ½|p|²``, ``Ẇ = pᵀτ_t − pᵀd_t ≤ Q(ν_t) = |p_1| F_1 + |p_2| F_2 − pᵀd_t``:

    * W never exceeds ``W_max = max(W(0), W*)``, ``W*`` the largest W on ``{Q ≥ 0}``, and
      ``W(t) ≤ W(0) + Q_max t``;
    * where the damping dissipates (``pᵀd_t ≥ 0``, checked), ``|p|`` grows at most at
      ``F_t = |(F_1, F_2)|``: ``|p(t)| ≤ |p(0)| + F_t t``.

    The speed over ground is at most ``|p|/σ + |V_c|``, σ the least singular value of
    ``M_t``. ``applies`` False, with ``why``, where the model lacks the form."""
    h = _hull(scenario, tau_w_max, current)
    if isinstance(h, str):
        return {"applies": False, "why": h}
    M, F = h.M, h.F
    if np.abs(M[:2, 2]).max() > 1e-12 * np.abs(M).max():
        return {"applies": False, "why": "the impulse has a yaw term (M's m13, m23)"}
    Mt = M[:2, :2]

    def minus_d(nu: np.ndarray) -> np.ndarray:  # −d_t = (M ν̇)_t + r × p at τ = 0, (3, k) -> (2, k)
        p = Mt @ nu[:2]
        return (M @ h.free(nu))[:2] + np.vstack([-nu[2] * p[1], nu[2] * p[0]])

    nu = np.random.default_rng(0).normal(size=(3, 400)) * np.array([[2.0], [2.0], [2.0 / h.L]])
    free = nu * np.array([[1.0], [1.0], [0.0]])
    d_r, d_0 = minus_d(nu), minus_d(free)
    if np.abs(d_r - d_0).max() > 1e-9 * (1.0 + np.abs(d_0).max()):
        return {"applies": False, "why": "the (u, v) damping depends on r"}

    def plane(nut: np.ndarray) -> np.ndarray:
        return minus_d(np.vstack([nut, np.zeros((1, nut.shape[1]))]))

    def Q(nut: np.ndarray) -> np.ndarray:
        p = Mt @ nut
        return np.abs(p).T @ F[:2] + np.einsum("ik,ik->k", p, plane(nut))

    th = (np.arange(IMPULSE_DIRECTIONS) + 0.5) * 2.0 * np.pi / IMPULSE_DIRECTIONS
    dirs = np.stack([np.cos(th), np.sin(th)], axis=1)
    Q_max, W_star = _rays(Q, dirs, lambda nb: 0.5 * np.sum((nb @ Mt.T) ** 2, axis=1))
    grid = (dirs[:, :, None] * RADII).transpose(1, 0, 2).reshape(2, -1)
    dissipates = float(np.max(np.einsum("ik,ik->k", Mt @ grid, plane(grid)))) <= 0.0
    p0 = float(np.hypot(*(Mt @ h.nu0[:2])))
    sigma = float(np.linalg.svd(Mt, compute_uv=False)[-1])
    W_max = ENVELOPE_SAFETY * max(0.5 * p0 * p0, W_star)
    return {"applies": True, "V_max": math.sqrt(2.0 * W_max) / sigma + h.Vc, "W_max": W_max,
            "W0": 0.5 * p0 * p0, "Q_max": ENVELOPE_SAFETY * Q_max, "p0": p0,
            "F_t": float(np.hypot(F[0], F[1])) if dissipates else None, "sigma": sigma,
            "current": h.Vc, "directions": IMPULSE_DIRECTIONS, "safety": ENVELOPE_SAFETY}


def reach(env: dict[str, Any], t: np.ndarray, impulse: dict[str, Any] | None = None,
          ) -> np.ndarray:
    """The largest distance over ground the vessel can have covered by each time of ``t`` (from
    0, increasing): the right Riemann sum of the speed bound ``√(2 min(E_max, E0 + P_max t)/λ)
    + |V_c|`` (:func:`speed_envelope`) — or, where the ``impulse`` envelope applies
    (:func:`impulse_envelope`), of the least of that and its bounds ``√(2 min(W_max, W0 +
    Q_max t))/σ + |V_c|`` and ``(|p0| + F_t t)/σ + |V_c|``; each never decreases, so the sum
    bounds its integral from above."""
    E = np.minimum(env["E_max"], env["E0"] + env["P_max"] * t)
    speed = np.sqrt(2.0 * E / env["lambda_uv"]) + env["current"]
    if impulse is not None and impulse.get("applies"):
        p = np.sqrt(2.0 * np.minimum(impulse["W_max"], impulse["W0"] + impulse["Q_max"] * t))
        if impulse["F_t"] is not None:
            p = np.minimum(p, impulse["p0"] + impulse["F_t"] * t)
        speed = np.minimum(speed, p / impulse["sigma"] + impulse["current"])
    return np.concatenate([[0.0], np.cumsum(speed[1:] * np.diff(t))])


def certificate(scenario: Any, w: World, env: dict[str, Any],
                impulse: dict[str, Any] | None = None) -> dict[str, Any] | None:
    """The speed-envelope certificate: the first sampled ``t`` with ``|p_d(t) − p(0)| −
    reach(t) > b1(t)`` (then no admissible input keeps ``R_e < b1`` at t), or None;
    ``bounds`` names the speed bounds :func:`reach` used."""
    if env.get("V_max") is None:
        return None
    x0 = scenario.initial
    covered = reach(env, w.t, impulse)
    gap = np.hypot(w.x_d - x0.x, w.y_d - x0.y) - covered - w.b1
    hit = np.nonzero(gap > 0.0)[0]
    if len(hit) == 0:
        return None
    i = int(hit[0])
    dist = float(np.hypot(w.x_d[i] - x0.x, w.y_d[i] - x0.y))
    both = impulse is not None and impulse.get("applies")
    return {"kind": "speed-envelope", "bounds": ["energy", "impulse"] if both else ["energy"],
            "t": float(w.t[i]), "distance": dist,
            "V_max": env["V_max"], "reach": float(covered[i]), "b1": float(w.b1[i]),
            "statement": (f"at t = {w.t[i]:g} s the reference is {dist:.6g} from p(0), the "
                          f"vessel at most {covered[i]:.6g} (its speed bound's integral), "
                          f"short by more than b1(t) = {w.b1[i]:.6g}")}


def proof(scenario: Any, w: World) -> tuple[dict[str, Any], dict[str, Any] | None,
                                            dict[str, Any] | None]:
    """``(speed envelope, impulse envelope, certificate)`` of ``scenario`` in its world ``w``,
    the disturbance's largest force per axis taken from ``w``; the impulse envelope only where
    the speed envelope exists, the certificate None where they prove nothing."""
    tau_w_max = np.max(np.abs(w.tau_w), axis=0)
    env = speed_envelope(scenario, tau_w_max, w.current)
    imp = impulse_envelope(scenario, tau_w_max, w.current) if env.get("V_max") else None
    return env, imp, certificate(scenario, w, env, imp)


# --- the optimal-control problem ---------------------------------------------------------------

@dataclass
class Plan:
    """A solve: the nodes' states ``X`` (6×(N+1)), the commands ``U`` (2×N), the predicted
    ``max R_e/b1`` over the substeps and IPOPT's account."""

    X: np.ndarray
    U: np.ndarray
    predicted_max_R_n: float
    status: str
    success: bool
    iterations: int
    wall_s: float
    #: the gains of the time-varying LQR about the plan (N×2×6), :func:`tvlqr`
    K: np.ndarray
    #: how the plan was made (:class:`PlanKind`)
    kind: PlanKind = NOMINAL


def _start(scenario: Any) -> np.ndarray:
    x0 = scenario.initial
    return np.array([x0.x, x0.y, x0.psi, x0.u, x0.v, x0.r], dtype=float)


def _guess(scenario: Any, w: World, N: int, x_start: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """States on the reference (its heading, speed and turn rate; sway 0) and the commands
    that hold them, clipped to the limits: IPOPT's first iterate."""
    from ..models.symbolic import vessel_function

    step = 2 * SUBSTEPS
    t = w.t[::step]
    xd, yd, psid = w.x_d[::step], w.y_d[::step], w.psi_d[::step]
    U_ref = np.hypot(np.gradient(xd, t), np.gradient(yd, t))
    r_ref = np.gradient(psid, t)
    X = np.vstack([xd, yd, psid, U_ref, np.zeros_like(t), r_ref])
    X[:, 0] = x_start
    X[2] += np.round((x_start[2] - X[2, 0]) / (2 * np.pi)) * 2 * np.pi
    V = scenario.component("vessel")
    M = np.asarray(V.mass_matrix(scenario.vessel), dtype=float)
    f = vessel_function(V, scenario.vessel)
    free = np.asarray(f.map(N + 1)(X, np.zeros((3, N + 1)), w.current[::step].T))
    U = np.vstack([M[0, 0] * (np.gradient(U_ref, t) - free[3]),
                   M[2, 2] * (np.gradient(r_ref, t) - free[5])])[:, :N]
    for i, limit in enumerate(scenario.command_limits()):
        if limit is not None:
            U[i] = np.clip(U[i], -limit, limit)
    return X, U


def _scales(scenario: Any, w: World, U: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Scales of the state and of the command for the NLP's variables."""
    V = scenario.component("vessel")
    L = float(getattr(V, "length", 1.0) or 1.0)
    speed = max(float(np.max(np.hypot(np.diff(w.x_d), np.diff(w.y_d)) / np.diff(w.t))), 1e-3)
    pos = max(float(scenario.performance.b0), 1e-3)
    Sx = np.array([pos, pos, 1.0, speed, speed, speed / L])
    Su = np.array([lim if lim is not None else max(float(np.max(np.abs(U[i]))), 1e-3)
                   for i, lim in enumerate(scenario.command_limits())])
    return Sx, Su


def _kept(lo: Any, hi: Any, headroom: float) -> tuple[Any, Any]:
    """The range ``[lo, hi]`` less ``headroom`` of its extent on each side of its point
    nearest zero (``±L`` becomes ``±(1 − headroom) L``; ``[0, hi]`` becomes ``[0, (1 −
    headroom) hi]``): the part a plan may use. No headroom: the range itself, to the bit."""
    a = np.clip(0.0, lo, hi)
    keep = 1.0 - headroom
    return headroom * a + keep * np.asarray(lo), headroom * a + keep * np.asarray(hi)


def _relative_speed(ca: Any, Xv: Any, Sx: np.ndarray, w: World, N: int) -> Any:
    """Mean over the nodes of ``|ṗ − ṗ_d|² / S_v²``: the velocity over ground (body
    velocity turned by ψ) less the reference's, per its speed scale ``S_v`` (:func:`_scales`)."""
    step = 2 * SUBSTEPS
    vxd = np.gradient(w.x_d, w.t)[::step][: N + 1]
    vyd = np.gradient(w.y_d, w.t)[::step][: N + 1]
    psi, u, v = Xv[2, :] * Sx[2], Xv[3, :] * Sx[3], Xv[4, :] * Sx[4]
    ex = u * ca.cos(psi) - v * ca.sin(psi) - vxd[None, :]
    ey = u * ca.sin(psi) + v * ca.cos(psi) - vyd[None, :]
    return ca.sum2(ex * ex + ey * ey) / (Sx[3] ** 2 * (N + 1))


def solve(scenario: Any, w: World, grid: float, N: int, margin: float = MARGIN,
          error: np.ndarray | None = None, warm: Plan | None = None,
          kind: PlanKind = NOMINAL) -> Plan:
    """The NLP of the module docstring over ``N`` intervals of ``grid`` from the scenario's
    initial state; ``error`` (n×3 at the world's times) a known force error added to the
    disturbance; ``warm`` a plan to start from; ``kind`` how the plan is made
    (:class:`PlanKind`: the limits it may use, the objective's speed term, the LQR's weight)."""
    from ..models.symbolic import allocation_of, casadi, vessel_function

    ca = casadi()
    t0 = time.perf_counter()
    f = vessel_function(scenario.component("vessel"), scenario.vessel)
    G, A, lo, hi, _ = allocation_of(scenario.component("thruster"), scenario.thruster)
    h = grid / SUBSTEPS
    forces = w.tau_w + (0.0 if error is None else error)
    W = np.hstack([forces, w.current]).T  # 5 × n
    x_start = _start(scenario)
    X_init, U_init = ((warm.X, warm.U) if warm is not None
                      else _guess(scenario, w, N, x_start))
    Sx, Su = _scales(scenario, w, U_init)

    # one interval: RK4 over SUBSTEPS substeps with the command held; the positions reached
    xs, us, ws = ca.SX.sym("x", 6), ca.SX.sym("u", 2), ca.SX.sym("w", 5, 2 * SUBSTEPS + 1)
    x = xs * Sx
    tau_c = ca.mtimes(ca.DM(G), us * Su)
    pos = []
    for j in range(SUBSTEPS):
        w0, w1, w2 = ws[:, 2 * j], ws[:, 2 * j + 1], ws[:, 2 * j + 2]
        k1 = f(x, tau_c + w0[:3], w0[3:])
        k2 = f(x + 0.5 * h * k1, tau_c + w1[:3], w1[3:])
        k3 = f(x + 0.5 * h * k2, tau_c + w1[:3], w1[3:])
        k4 = f(x + h * k3, tau_c + w2[:3], w2[3:])
        x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        pos.append(x[:2])
    F = ca.Function("interval", [xs, us, ws], [x / Sx, ca.horzcat(*pos)])
    Fm = F.map(N, "serial")

    opti = ca.Opti()
    Xv, Uv = opti.variable(6, N + 1), opti.variable(2, N)
    opti.subject_to(Xv[:, 0] == x_start / Sx)
    # 5 × N(2S+1): the map's column blocks, interval k's stages (its end shared with k + 1)
    Wall = ca.DM(np.hstack([W[:, 2 * SUBSTEPS * k: 2 * SUBSTEPS * (k + 1) + 1]
                            for k in range(N)]))
    Xn, P = Fm(Xv[:, :-1], Uv, Wall)
    opti.subject_to(Xv[:, 1:] == Xn)
    ends = np.arange(1, SUBSTEPS * N + 1) * 2  # world index of each substep's end
    dx = P[0, :] - w.x_d[ends][None, :]
    dy = P[1, :] - w.y_d[ends][None, :]
    b = (1.0 - margin) * w.b1[ends]
    opti.subject_to((dx * dx + dy * dy) / (b * b)[None, :] <= 1.0)
    for i, limit in enumerate(scenario.command_limits()):
        if limit is not None:
            a, b = _kept(-limit, limit, kind.headroom)
            opti.subject_to(opti.bounded(a / Su[i], Uv[i, :], b / Su[i]))
    if len(A):
        T = ca.mtimes(ca.DM(A * Su[None, :]), Uv)
        lo_k, hi_k = _kept(lo, hi, kind.headroom)
        for j in range(len(A)):
            opti.subject_to(opti.bounded(lo_k[j], T[j, :], hi_k[j]))
    act = scenario.actuator
    for i, key in enumerate(("tau_u_rate", "tau_r_rate")):
        rate = getattr(act, key, math.inf)
        if math.isfinite(rate) and N > 1:
            d = Uv[i, 1:] - Uv[i, :-1]
            opti.subject_to(opti.bounded(-rate * grid / Su[i], d, rate * grid / Su[i]))
    track = ca.sum2((dx * dx + dy * dy) / (w.b1[ends] ** 2)[None, :]) / (SUBSTEPS * N)
    if kind.relative_speed:
        track = track + kind.relative_speed * _relative_speed(ca, Xv, Sx, w, N)
    dU = Uv[:, 1:] - Uv[:, :-1]
    opti.minimize(track + SMOOTH * ca.sumsqr(dU) / max(N - 1, 1)
                  + EFFORT * ca.sumsqr(Uv) / N)
    opti.set_initial(Xv, X_init / Sx[:, None])
    opti.set_initial(Uv, U_init / Su[:, None])
    # expanded into one SX graph: evaluated faster than the map of intervals kept as MX
    opti.solver("ipopt", {"expand": True, "print_time": False, "show_eval_warnings": False},
                dict(IPOPT))
    try:
        sol = opti.solve()
        val = sol.value
    except RuntimeError:  # not converged: keep the last iterate (it is replayed all the same)
        val = opti.debug.value
    stats = opti.stats()
    Xs, Us = np.asarray(val(Xv)) * Sx[:, None], np.asarray(val(Uv)) * Su[:, None]
    Pv = np.asarray(Fm(Xs[:, :-1] / Sx[:, None], Us / Su[:, None], Wall)[1])
    pred = float(np.max(np.hypot(Pv[0] - w.x_d[ends], Pv[1] - w.y_d[ends]) / w.b1[ends]))
    K = tvlqr(F, Xs, Us, Wall, Sx, Su, w, N, kind.track_share)
    return Plan(Xs, Us, pred, str(stats.get("return_status", "")), bool(stats.get("success")),
                int(stats.get("iter_count", -1)), time.perf_counter() - t0, K, kind)


def tvlqr(F: Any, X: np.ndarray, U: np.ndarray, Wall: Any, Sx: np.ndarray, Su: np.ndarray,
          w: World, N: int, share: float = TRACK_SHARE) -> np.ndarray:
    """Gains ``K_k`` (N×2×6, physical units) of the time-varying LQR about the plan: the
    interval map linearised at each node, ``δx_{k+1} = A_k δx_k + B_k δu_k``, and the Riccati
    recursion ``K_k = (R + BᵀPB)⁻¹BᵀPA``, ``P ← Q_k + AᵀP(A − BK)`` backwards from ``P_N =
    Q_N`` (Anderson & Moore, *Optimal Control: Linear Quadratic Methods*, 1990, §2.3), with
    ``Q_k`` of :func:`_Q` (``share`` its share), ``R = I`` on the command in its scale. The
    witness is run with ``c_k = U_k − K_k (x_k − X_k)``
    (:func:`track`): a plan of an unstable vessel (the Munk moment of the paper's hull doubles
    a yaw error in a fraction of a second at speed) is followed where open loop it is not."""
    from ..models.symbolic import casadi

    ca = casadi()
    xs, us, ws = F.mx_in()
    nxt = F(xs, us, ws)[0]
    J = ca.Function("interval_jacobians", [xs, us, ws],
                    [ca.jacobian(nxt, xs), ca.jacobian(nxt, us)])
    A_all, B_all = J.map(N, "serial")(X[:, :-1] / Sx[:, None], U / Su[:, None], Wall)
    A_all, B_all = np.asarray(A_all), np.asarray(B_all)
    Dx, Dxi = np.diag(Sx), np.diag(1.0 / Sx)
    b1 = w.b1[::2 * SUBSTEPS][: N + 1]
    R = np.eye(2)
    P = _Q(b1[N], Sx, share)
    K = np.zeros((N, 2, 6))
    for k in range(N - 1, -1, -1):
        A = Dx @ A_all[:, 6 * k: 6 * k + 6] @ Dxi  # the scaled map in physical units
        B = Dx @ B_all[:, 2 * k: 2 * k + 2]  # physical state per scaled command
        Kk = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)  # the scaled command's gain
        P = _Q(b1[k], Sx, share) + A.T @ P @ (A - B @ Kk)
        P = 0.5 * (P + P.T)
        K[k] = np.diag(Su) @ Kk
    return K


def _Q(b1: float, Sx: np.ndarray, share: float = TRACK_SHARE) -> np.ndarray:
    """The state weight of :func:`tvlqr` at a node: a position error of ``share b1``, and an
    error of ``share`` of each other state's scale, cost as much as a command error of its
    whole scale."""
    q = 1.0 / (share * Sx) ** 2
    q[:2] = 1.0 / (share * b1) ** 2
    return np.diag(q)


def track(scenario: Any, plan: Plan, grid: float, horizon: float) -> np.ndarray:
    """The commands of the plan followed in the real closed loop (the scenario's whole chain,
    :class:`usvtrack.sim.machine.LoopMachine`): at each grid node ``c_k = U_k − K_k (x_k −
    X_k)`` (heading error wrapped) clipped to the command limits, held over the interval. The
    loop is deterministic, so replaying these commands as a table gives the same run."""
    from ..core.status import Status
    from ..sim.machine import LoopMachine

    step = round(grid / scenario.simulation.Ts)
    N = plan.U.shape[1]
    m = LoopMachine(replay_scenario(scenario, plan.U, grid, horizon), stop_at_bound=False)
    m.reset()
    n_total = m.args.N
    lim = [np.inf if v is None else v for v in scenario.command_limits()]
    out = plan.U.copy()
    for k in range(N):
        if m.k >= n_total:
            break
        e = np.asarray(m.xs[:6], dtype=float) - plan.X[:, k]
        e[2] = (e[2] + np.pi) % (2 * np.pi) - np.pi
        c = plan.U[:, k] - plan.K[k] @ e
        c = np.clip(c, [-lim[0], -lim[1]], [lim[0], lim[1]])
        out[:, k] = c
        held = m.hold(float(c[0]), float(c[1]), step)
        if held.status != Status.OK:
            out[:, k + 1:] = 0.0
            break
    return out


# --- the replay --------------------------------------------------------------------------------

def replay_scenario(scenario: Any, U: np.ndarray, grid: float, horizon: float) -> Any:
    """The scenario with its controller replaced by ``replay`` of the commands ``U`` (2×N, one
    column per grid interval), over ``horizon``."""
    s = scenario.set_all([("controller.name", "replay"), ("controller.dt", float(grid)),
                          ("controller.tau_u", [float(v) for v in U[0]]),
                          ("controller.tau_r", [float(v) for v in U[1]]),
                          ("simulation.T", float(horizon))])
    return s.replace(name=f"{scenario.name}-witness",
                     description=f"feasibility witness of {scenario.name}: the optimal input "
                                 "sequence, replayed open loop (usvtrack feasibility)")


def _applied(r: Any) -> np.ndarray:
    """The forces ``(X, Y, N)`` the hull received at each recorded sample: the thrusters'
    ``applied_*`` signals where they declare them, else what the link delivered, else the
    quantizers' output."""
    n = len(r)
    if "applied_u" in r:
        return np.stack([r["applied_u"], r["applied_v"] if "applied_v" in r else np.zeros(n),
                         r["applied_r"]], axis=1)
    if "recv_tau_u" in r:
        return np.stack([r["recv_tau_u"], np.zeros(n), r["recv_tau_r"]], axis=1)
    return np.stack([r["Q_tau_u"], np.zeros(n), r["Q_tau_r"]], axis=1)


def _force_error(r: Any, w: World, U: np.ndarray, G: np.ndarray, grid: float) -> np.ndarray:
    """Applied minus planned forces of a replay, averaged over the half substep around each of
    the world's times (zero past the end of the replay)."""
    Ts = r.config.simulation.Ts
    planned = (G @ U)  # 3 × N
    k = np.minimum((r.t / grid + 0.5 * Ts / grid).astype(int), U.shape[1] - 1)
    err = _applied(r) - planned[:, k].T
    half = grid / (2 * SUBSTEPS)
    out = np.zeros((len(w.t), 3))
    edges = np.searchsorted(r.t, np.concatenate([w.t - 0.5 * half, [w.t[-1] + 0.5 * half]]))
    csum = np.vstack([np.zeros((1, 3)), np.cumsum(err, axis=0)])
    for i in range(len(w.t)):
        a, b = edges[i], edges[i + 1]
        if b > a:
            out[i] = (csum[b] - csum[a]) / (b - a)
    return out


def _approximations(scenario: Any) -> list[str]:
    """What the NLP leaves out of the scenario's chain (the replay keeps all of it)."""
    out = []
    for ch in ("u", "r"):
        q = scenario.component_name(f"quantizer_{ch}")
        if q != "none":
            out.append(f"quantizer.{ch} = {q!r}: the optimiser works on the unquantized channel "
                       "(a quantizer is discontinuous); the replay quantizes")
    link = scenario.component_name("link")
    if link != "ideal":
        out.append(f"link = {link!r}: the optimiser assumes every command arrives at once; "
                   "the replay goes through the link")
    thr = scenario.component_name("thruster")
    if thr != "ideal":
        out.append(f"thruster = {thr!r}: the optimiser uses its settled allocation and limits "
                   "(shaft and thrust lags left out); the replay runs its step")
    if scenario.component_name("actuator") != "saturation":
        out.append(f"actuator = {scenario.component_name('actuator')!r}: its rate limits are "
                   "constraints between grid intervals; the replay runs its step")
    out.append(f"the disturbance and the reference are the simulator's own, sampled every "
               f"half substep; RK4 with {SUBSTEPS} substeps per interval against the "
               "simulator's RK4 at Ts")
    return out


def _search(scenario: Any, w: World, grid: float, N: int, horizon: float, margin: float,
            rounds: int, log: list, say) -> tuple:
    """For each of :data:`PLAN_KINDS` until a replay keeps the bound, up to ``rounds``
    rounds: solve, follow the plan in the real loop (:func:`track`), replay the commands, feed
    the replay's force error into the next solve of that kind (module docstring). ``(kept,
    witness scenario, its summary, its plan)`` of the best replay."""
    best = None
    for kind in PLAN_KINDS:
        best = _rounds(scenario, w, grid, N, horizon, margin, rounds, log, say, kind, best)
        if best[0]:
            break
    return best


def _rounds(scenario: Any, w: World, grid: float, N: int, horizon: float, margin: float,
            rounds: int, log: list, say, kind: PlanKind, best: tuple | None) -> tuple:
    """The rounds of :func:`_search` with plans of one ``kind``; ``best`` the best so far."""
    from ..models.symbolic import allocation_of
    from ..sim.simulate import simulate

    G, *_ = allocation_of(scenario.component("thruster"), scenario.thruster)
    error, plan = None, None
    for _ in range(rounds):
        plan = solve(scenario, w, grid, N, margin, error=error, warm=plan, kind=kind)
        commands = track(scenario, plan, grid, horizon)
        ws = replay_scenario(scenario, commands, grid, horizon)
        r = simulate(ws, log_every=1)  # every sample: the force error of the next round
        s = r.summary
        kept = r.status == "ok" and s["max_R_n"] < 1.0
        log.append({
            "round": len(log) + 1, "plan": kind.name, "solver_status": plan.status,
            "solver_success": plan.success,
            "iterations": plan.iterations, "solve_wall_s": round(plan.wall_s, 3),
            "predicted_max_R_n": plan.predicted_max_R_n, "replay_status": r.status,
            "replay_max_R_n": s["max_R_n"], "replay_t_end": s["t_end"]})
        say(f"round {len(log)} ({kind.name} plan): IPOPT {plan.status}, {plan.iterations} "
            f"iterations ({plan.wall_s:.1f} s), predicted max R_n "
            f"{plan.predicted_max_R_n:.3f}; replay {r.status}, max R_n {s['max_R_n']:.3f}")
        if best is None or (kept, -s["max_R_n"]) > (best[0], -best[2]["max_R_n"]):
            best = (kept, ws, s, plan)
        if kept:
            break
        error = _force_error(r, w, commands, G, grid)
    return best


def feasibility(scenario: Any, out: Path, *, horizon: float | None = None,
                grid: float | None = None, margin: float = MARGIN, rounds: int = ROUNDS,
                echo=None) -> dict[str, Any]:
    """Decide one scenario (module docstring) and write ``out/feasibility.json`` (and
    ``out/witness.toml`` when feasible) into the existing directory ``out``; returns the JSON's
    content."""
    from ..config import dumps

    t_start = time.perf_counter()
    horizon, grid, N = check_options(scenario, horizon, grid, margin)
    say = echo or (lambda s: None)
    w = world(scenario, grid, N)
    env, imp, cert = proof(scenario, w)
    doc: dict[str, Any] = {
        "scenario": scenario.name, "horizon_s": horizon, "grid_s": grid, "intervals": N,
        "substeps": SUBSTEPS, "margin": margin, "speed_envelope": env,
        "impulse_envelope": imp, "certificate": cert,
        "approximations": _approximations(scenario), "rounds": [], "witness": None}
    if cert is not None:
        doc.update(verdict="infeasible", solver=None)
    else:
        best = _search(scenario, w, grid, N, horizon, margin, rounds, doc["rounds"], say)
        kept, ws, s, plan = best
        doc["solver"] = {"status": plan.status, "success": plan.success,
                         "iterations": plan.iterations, "wall_s": round(plan.wall_s, 3),
                         "plan": plan.kind.name}
        doc["verdict"] = "feasible" if kept else "undecided"
        doc["witness"] = {"file": "witness.toml" if kept else None, "max_R_n": s["max_R_n"],
                          "margin": 1.0 - s["max_R_n"], "status": s["status"],
                          "message": s["message"]}
        if kept:
            (out / "witness.toml").write_text(dumps(ws), encoding="utf-8")
    doc["wall_s"] = round(time.perf_counter() - t_start, 3)
    doc = _finite(doc)
    (out / "feasibility.json").write_text(json.dumps(doc, indent=2, allow_nan=False) + "\n",
                                          encoding="utf-8")
    return doc


def _finite(v: Any) -> Any:
    """``v`` with every non-finite float (a diverged replay's max R_n) as None: strict JSON."""
    if isinstance(v, dict):
        return {k: _finite(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_finite(x) for x in v]
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


# --- the cache of verdicts ---------------------------------------------------------------------

def _decided(scenario: Any) -> Any:
    """What a verdict depends on: the scenario without its law, its sensor and its estimator
    (the witness is an input sequence: what a law would see plays no part). The law becomes
    open-loop at its defaults: an open-loop law's own commands are a law too."""
    s = _open_loop(scenario, scenario.simulation.T).set_all([("sensor.kind", "ideal"),
                                                             ("estimator.kind", "none")])
    return s.replace(name="-", description="-")


def verdict_key(scenario: Any, horizon: float | None = None) -> str:
    """A hash of everything a verdict depends on: the scenario (:func:`_decided`), the
    horizon, the oracle's code (:func:`_oracle_code`) and the two compiled loops it runs — the
    world's run without command and the replay's (:func:`usvtrack.sim.compose.loop_module`,
    whose name hashes every source its combination uses). Editing a law, or any kernel that
    neither loop uses, keeps every verdict."""
    import hashlib

    from ..config import dumps
    from ..sim.compose import loop_module

    decided = _decided(scenario)
    h = hashlib.sha256(dumps(decided).encode())
    h.update(repr(horizon).encode())
    h.update(_oracle_code().encode())
    T = decided.simulation.T
    for s in (decided, replay_scenario(decided, np.zeros((2, 1)), T, T)):  # the world, a replay
        h.update(loop_module(s).__name__.encode())
    return h.hexdigest()[:20]


@functools.cache
def _oracle_code() -> str:
    """A hash of the oracle's own code, once per process: this module, the symbolic models,
    the Python that steps and runs the loops, and CasADi's version (it ships IPOPT)."""
    import hashlib
    from importlib import metadata

    from ..models import symbolic
    from ..sim import machine, simulate, stepped

    try:
        version = metadata.version("casadi")
    except metadata.PackageNotFoundError:  # no verdict can have been computed: keys still work
        version = "-"
    h = hashlib.sha256(version.encode())
    for mod in (__file__, symbolic.__file__, machine.__file__, simulate.__file__,
                stepped.__file__):
        h.update(Path(mod).read_bytes())
    return h.hexdigest()


def cache_path(scenario: Any, horizon: float | None = None) -> Path:
    """Where :func:`cached_verdict` keeps the verdict of ``scenario``."""
    from ..core.jit import COMBINATIONS_DIR

    return COMBINATIONS_DIR.parent / "feasibility" / f"{verdict_key(scenario, horizon)}.json"


def verdict_at(path: Path) -> dict[str, Any] | None:
    """The verdict kept at ``path`` (a :func:`cache_path`), or None if none was computed for
    this code version (a damaged entry counts as none: :func:`cached_verdict` computes it
    again)."""
    try:
        return json.loads(path.read_text(encoding="utf-8")) if path.is_file() else None
    except (OSError, ValueError):
        return None


def cached_verdict(scenario: Any, horizon: float | None = None, echo=None) -> dict[str, Any]:
    """The content of ``feasibility.json`` for ``scenario`` (default options), computed once
    per scenario and code version and kept in the cache directory (beside the compiled
    combinations: ``$USVTRACK_CACHE_DIR``, else ``~/.cache/usvtrack``)."""
    import os
    import tempfile

    path = cache_path(scenario, horizon)
    doc = verdict_at(path)
    if doc is not None:
        return doc
    with tempfile.TemporaryDirectory() as tmp:
        doc = feasibility(scenario, Path(tmp), horizon=horizon, echo=echo)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        part = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        part.write_text(json.dumps(doc, indent=2, allow_nan=False) + "\n", encoding="utf-8")
        os.replace(part, path)
    except OSError:  # an unwritable cache: the verdict is still returned
        pass
    return doc
