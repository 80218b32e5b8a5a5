"""A Gymnasium environment whose world is any usvtrack scenario.

The scenario's vessel, reference, disturbance, actuator and quantizers are the world; the agent
takes the controller's place. One :meth:`TrackingEnv.step` holds the agent's command over
``frame_skip`` control samples inside the scenario's compiled loop (:func:`env_advance` in
``usvtrack/sim/loop.py``: the sample of :func:`usvtrack.simulate` — its verdicts, actuator,
quantizers, link, thrusters and RK4 step — with the agent in the controller's place), so no
Python runs per sample or per RK4 stage, and an episode ends with the status a run of the same
commands would (``pp_violated``, ``saturated``: the bound lost with the forces at their limits,
``diverged``).

Action: ``(τ_u, τ_r)`` scaled to ``[−1, 1]`` by ``tau_u_max``, ``tau_r_max`` (choose powers of two
and the scaling is exact). Observation (:data:`OBSERVATION_NAMES`): the position error in the
body axes, ``R_e``, the line-of-sight heading error, ν, the reference's rates, the bound ``b1``
and ``R_n``, all of what the scenario's sensor (and estimator) show — the true state with the
default ``ideal`` sensor, a noisy, late GNSS fix with ``[sensor] kind = "gnss"`` — as a law reads
them. Reward per step (on the vessel's true ``R_n``: the bound is the real vessel's), with the
weights of :class:`RewardWeights`:
``−w_error R_n² − w_effort (a_u² + a_r²) − w_transmissions (sent changes) + w_margin (1 − R_n)``,
and ``−w_failure`` once when the episode terminates. ``terminated``: the bound crossed (when the
scenario's controller slot would stop there — set ``stop_at_bound``) or the state diverged;
``truncated``: the horizon ``T`` reached.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..config import Scenario, load_config
from ..core.status import Status
from ..sim.machine import LoopMachine

__all__ = ["TrackingEnv", "TrackingVectorEnv", "RewardWeights", "InitialDistribution",
           "OBSERVATION_NAMES", "OBSERVATION_QUANTITIES", "Scales", "scales"]

OBSERVATION_NAMES = ("x_e_body", "y_e_body", "R_e", "psi_e", "u", "v", "r", "xd_dot", "yd_dot",
                     "psi_d_dot", "b1", "R_n")
#: the kind of quantity of each observation, for its unit and its normalising scale
OBSERVATION_QUANTITIES = ("length", "length", "length", "angle", "speed", "speed", "rate",
                          "speed", "speed", "rate", "length", "ratio")
#: the normalised observation is clipped to ±this
OBS_CLIP = 10.0


class Scales(NamedTuple):
    """What the environment's numbers are measured against (docs/rl.md): the command that
    action ±1 means per channel, with where it came from, and the observation's scales."""

    tau_u: float
    tau_r: float
    source_u: str
    source_r: str
    #: b1(0), the reference's speed U (or 0.1 L per unit time if it is still) and U/L
    length: float
    speed: float
    rate: float

    def observation(self) -> np.ndarray:
        """The scale of each observation of :data:`OBSERVATION_NAMES`."""
        by = {"length": self.length, "angle": math.pi, "speed": self.speed, "rate": self.rate,
              "ratio": 1.0}
        return np.array([by[q] for q in OBSERVATION_QUANTITIES])


def scales(s: Scenario) -> Scales:
    """The action and observation scales of scenario ``s`` (docs/rl.md, "Actions").

    Each channel's command at action ±1 is the actuator's limit where it is finite, else the
    thrusters' (:meth:`usvtrack.Thruster.force_limits`), else derived from the vessel, with
    ``U`` the reference's speed and ``L`` the hull's length: ``τ_u = m11 2U/(L/U) + d11(2U) 2U``,
    the force that takes the vessel from rest to twice the reference's speed in the time the
    reference travels a hull length, against the damping there; ``τ_r = 4 m33 (π/2)
    (2U/L)²``, the moment that turns the hull by a right angle, from rest to rest, in the time
    the reference travels half a hull length. (With these, the paper's law and the robust
    variant as policies, their commands clipped, keep the bound of paper-I from the default
    starts: docs/rl.md.)
    """
    vessel, vp = s.component("vessel"), s.vessel
    L = vessel.length or 1.0
    ref = s.component("reference")
    out = ref.kernel("output")(0.0, s.eta_d0, ref.kernel_params(s.reference, s))
    U = math.hypot(out[3], out[4]) or 0.1 * L
    M = vessel.mass_matrix(vp)
    derived = (float(M[0, 0]) * 2 * U / (L / U)
               + float(vessel.damping_matrix(vp, (2 * U, 0.0, 0.0))[0, 0]) * 2 * U,
               4.0 * float(M[2, 2]) * (math.pi / 2) * (2 * U / L) ** 2)
    lim, src = s.command_limits(), s.command_limit_sources()
    own = f"derived from vessel {s.component_name('vessel')!r}"
    tau = [d if v is None else v for v, d in zip(lim, derived, strict=True)]
    why = [own if w is None else w for w in src]
    return Scales(tau[0], tau[1], why[0], why[1], s.b1_0, U, U / L)


@dataclass(frozen=True)
class RewardWeights:
    """Weights of the reward's terms (see the module docstring)."""

    error: float = 1.0
    effort: float = 0.01
    transmissions: float = 0.0
    margin: float = 0.0
    failure: float = 100.0


@dataclass(frozen=True)
class InitialDistribution:
    """Where :meth:`TrackingEnv.reset` starts an episode: the vessel at a distance from the
    reference's initial point (uniform over the annulus), in any direction, heading within
    ``heading`` of the line of sight, with body velocities drawn uniformly. ``None`` for the
    scenario's own initial state."""

    distance: tuple[float, float] = (1.0, 20.0)
    bearing: tuple[float, float] = (-math.pi, math.pi)
    heading: tuple[float, float] = (-math.pi / 3, math.pi / 3)
    u: tuple[float, float] = (0.0, 0.5)
    v: tuple[float, float] = (-0.1, 0.1)
    r: tuple[float, float] = (-0.05, 0.05)


class TrackingEnv(gym.Env):
    """The tracking task of a scenario as a Gymnasium environment.

    Parameters
    ----------
    scenario : Scenario or str
        The world: a scenario, preset name or TOML file (its controller slot is ignored except
        for whether the bound ends an episode, see ``stop_at_bound``).
    tau_u_max, tau_r_max : float, optional
        The command that action ±1 means (default: :func:`scales`, from the scenario's
        actuator, thrusters or vessel).
    frame_skip : int
        Control samples per step.
    initial : InitialDistribution or None
        The distribution of initial states (None: the scenario's own, every episode).
    reward : RewardWeights
    stop_at_bound : bool
        End an episode when R_n reaches 1.
    observation : {"raw", "normalised"}
        ``raw``: the numbers in the vessel's units (float64, unbounded); ``normalised``: each
        divided by its scale (:meth:`Scales.observation`: lengths by b1(0), angles by π, speeds
        by the reference's speed, rates by U/L), float32, clipped to ±10.

    Examples
    --------
    >>> import usvtrack.envs, gymnasium
    >>> env = gymnasium.make("usvtrack/Tracking-v0", scenario="paper-I", frame_skip=100)
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape
    (12,)
    """

    metadata = {"render_modes": []}

    def __init__(self, scenario: Scenario | str = "paper-I", *, tau_u_max: float | None = None,
                 tau_r_max: float | None = None, frame_skip: int = 1,
                 initial: InitialDistribution | None = InitialDistribution(),
                 reward: RewardWeights = RewardWeights(), stop_at_bound: bool = True,
                 observation: str = "raw") -> None:
        self.scenario = scenario if isinstance(scenario, Scenario) else load_config(scenario)
        self.scales = scales(self.scenario)
        tau_u_max = self.scales.tau_u if tau_u_max is None else tau_u_max
        tau_r_max = self.scales.tau_r if tau_r_max is None else tau_r_max
        if not (tau_u_max > 0 and tau_r_max > 0):
            raise ValueError("tau_u_max and tau_r_max must be > 0")
        if int(frame_skip) < 1:
            raise ValueError("frame_skip must be an integer >= 1")
        if observation not in ("raw", "normalised"):
            raise ValueError("observation must be 'raw' or 'normalised'")
        self.normalised = observation == "normalised"
        self._obs_scale = self.scales.observation()
        self.limits = (float(tau_u_max), float(tau_r_max))
        self.frame_skip = int(frame_skip)
        self.initial = initial
        self.weights = reward
        self.stop_at_bound = bool(stop_at_bound)
        self.machine = LoopMachine(self.scenario, stop_at_bound=self.stop_at_bound)
        self._loop = self.machine.loop
        self._args = self.machine.args
        self.Ts = self._args.Ts
        self.N = self._args.N
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        n = len(OBSERVATION_NAMES)
        self.observation_space = (
            spaces.Box(-OBS_CLIP, OBS_CLIP, shape=(n,), dtype=np.float32) if self.normalised
            else spaces.Box(-np.inf, np.inf, shape=(n,), dtype=np.float64))

    # ------------------------------------------------------------------ gymnasium API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode (reproducible: the same seed gives the same initial state)."""
        super().reset(seed=seed)
        self.machine.reset(self._draw_initial())
        obs, _R_n = self._observe()
        return self.present(obs), self._info(Status.OK, 0, (0, 0))

    def step(self, action):
        """Hold the scaled action over ``frame_skip`` samples."""
        if self.machine.state is None:
            raise RuntimeError("call reset() before step()")
        a_u, a_r = (float(np.clip(x, -1.0, 1.0)) for x in np.asarray(action, dtype=float))
        held = self.machine.hold(a_u * self.limits[0], a_r * self.limits[1], self.frame_skip)
        status, trans = int(held.status), held.transmissions
        obs, R_n = self._observe()
        obs, reward, terminated, finite = _outcome(obs, R_n, status, (a_u, a_r), trans,
                                                   self.weights)
        truncated = not terminated and self._k >= self.N
        return self.present(obs), reward, terminated, bool(truncated), self._info(
            Status(status) if finite else Status.DIVERGED, self._k, trans)

    # ------------------------------------------------------------------ helpers
    def _draw_initial(self) -> tuple[float, ...]:
        i = self.scenario.initial
        if self.initial is None:
            return (i.x, i.y, i.psi, i.u, i.v, i.r)
        d, rng = self.initial, self.np_random
        lo, hi = d.distance
        dist = math.sqrt(rng.uniform(lo * lo, hi * hi))
        b = rng.uniform(*d.bearing)
        x_d0, y_d0, _ = self.scenario.eta_d0
        x, y = x_d0 + dist * math.cos(b), y_d0 + dist * math.sin(b)
        psi = math.atan2(y_d0 - y, x_d0 - x) + rng.uniform(*d.heading)
        return (x, y, psi, rng.uniform(*d.u), rng.uniform(*d.v), rng.uniform(*d.r))

    def _observe(self) -> tuple[np.ndarray, float]:
        """The observation (what the scenario's sensor and estimator show) and the true R_n."""
        case = self._args.case
        obs, R_n = self._loop.env_observation(self._k * self.Ts, self._state,
                                              case.parts.reference, case.pf)
        return np.array(obs), float(R_n)

    def present(self, obs: np.ndarray) -> np.ndarray:
        """The observation as the agent gets it (raw, or normalised: :class:`Scales`)."""
        if not self.normalised:
            return obs
        return np.clip(obs / self._obs_scale, -OBS_CLIP, OBS_CLIP).astype(np.float32)

    def _info(self, status: Status, k: int, trans) -> dict[str, Any]:
        """``t``; ``state``, the true ``(x, y, ψ, u, v, r, η_d)``; ``status``; ``transmissions``,
        per channel ``(u, r)`` the samples of this step at which the quantizer's sent value
        changed (what the run's summary counts)."""
        return {"t": k * self.Ts, "state": np.array(self._state[0]), "status": status.label,
                "transmissions": (int(trans[0]), int(trans[1]))}

    @property
    def _state(self) -> Any:
        return self.machine.state

    @property
    def _k(self) -> int:
        return self.machine.k

    @property
    def state(self) -> np.ndarray:
        """The integrated state ``(x, y, ψ, u, v, r, η_d)`` at the current sample."""
        return np.array(self._state[0])

    @property
    def t(self) -> float:
        """Time of the current sample [s]."""
        return self._k * self.Ts


def _outcome(obs: np.ndarray, R_n: float, status: int, action, trans, w: RewardWeights):
    """``(obs, reward, terminated, finite)`` of one step (the reward of the module docstring,
    on the true ``R_n``)."""
    terminated = status != Status.OK
    finite = bool(np.all(np.isfinite(obs))) and math.isfinite(R_n)
    if not finite:
        obs = np.nan_to_num(obs, nan=0.0, posinf=1e6, neginf=-1e6)
        terminated = True
    R_n_r = min(R_n, 10.0) if math.isfinite(R_n) and finite else 10.0
    a_u, a_r = action
    reward = (-w.error * R_n_r * R_n_r - w.effort * (a_u * a_u + a_r * a_r)
              - w.transmissions * (trans[0] + trans[1]) + w.margin * (1.0 - R_n_r))
    if terminated:
        reward -= w.failure
    return obs, float(reward), bool(terminated), finite


class TrackingVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` independent copies of one world stepped together (Gymnasium's VectorEnv
    API; an episode that ends is reset at the next step, ``NEXT_STEP`` autoreset).

    One compiled call (``env_advance_many`` in ``usvtrack/sim/loop.py``) advances every copy
    over its ``frame_skip`` samples and computes all observations; rewards are vectorised.
    Python runs per step, not per copy, except to reset a copy whose episode ended.
    """

    metadata = {"autoreset_mode": gym.vector.AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int, scenario: Scenario | str = "paper-I", **kwargs) -> None:
        from numba.typed import List

        self.envs = [TrackingEnv(scenario, **kwargs) for _ in range(int(num_envs))]
        self.num_envs = len(self.envs)
        e = self.envs[0]
        self.single_action_space = e.action_space
        self.single_observation_space = e.observation_space
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, self.num_envs)
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space,
                                                              self.num_envs)
        self._List = List
        self._states = None
        self._ks = np.zeros(self.num_envs, dtype=np.int64)
        self._done = np.zeros(self.num_envs, dtype=bool)
        self._obs = np.zeros((self.num_envs, len(OBSERVATION_NAMES)))
        self._R_n = np.zeros(self.num_envs)

    def _take(self, i: int) -> None:
        env = self.envs[i]
        self._states[i] = env._state
        self._ks[i] = env._k
        self._obs[i], self._R_n[i] = env._observe()

    def reset(self, *, seed: int | list[int] | None = None, options: dict | None = None):
        seeds = (seed if isinstance(seed, list) else
                 [None] * self.num_envs if seed is None else
                 [seed + i for i in range(self.num_envs)])
        for env, s in zip(self.envs, seeds, strict=True):
            env.reset(seed=s)
        self._states = self._List([env._state for env in self.envs])
        for i in range(self.num_envs):
            self._take(i)
        self._done[:] = False
        return self.envs[0].present(self._obs.copy()), {}

    def step(self, actions):
        e = self.envs[0]
        a = np.clip(np.asarray(actions, dtype=float).reshape(self.num_envs, 2), -1.0, 1.0)
        taus = a * np.array(e.limits)
        status = np.zeros(self.num_envs, dtype=np.int64)
        trans = np.zeros((self.num_envs, 2), dtype=np.int64)
        A = e._args
        e._loop.env_advance_many(self._ks, e.frame_skip, self._states, taus, A.case, A.Ts, A.N,
                                 A.k_win, self._obs, self._R_n, status, trans)
        w = e.weights
        finite = np.isfinite(self._obs).all(axis=1) & np.isfinite(self._R_n)
        obs = np.nan_to_num(self._obs, nan=0.0, posinf=1e6, neginf=-1e6)
        R_n = np.where(finite, np.minimum(np.nan_to_num(self._R_n, nan=10.0), 10.0), 10.0)
        term = (status != int(Status.OK)) | ~finite
        rew = (-w.error * R_n * R_n - w.effort * (a * a).sum(axis=1)
               - w.transmissions * trans.sum(axis=1) + w.margin * (1.0 - R_n)
               - w.failure * term)
        trunc = ~term & (self._ks >= e.N)
        for i in np.flatnonzero(self._done):  # NEXT_STEP autoreset: this step resets them
            self.envs[i].reset()
            self._take(i)
            obs[i], rew[i], term[i], trunc[i] = self._obs[i], 0.0, False, False
        self._done = term | trunc
        return e.present(obs), rew, term, trunc, {"transmissions": trans}
