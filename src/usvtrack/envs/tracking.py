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
them.

Reward (:func:`step_rewards`, on the vessel's true state: the bound is the real vessel's), with
the weights of :class:`RewardWeights`. A step that ends inside the bound scores

``w_alive − w_error e − w_effort (a_u² + a_r²)/2 − w_transmissions s + w_margin (1 − R_n)``,

with ``e = min(R_e/b1(0), 1)`` the distance to the reference on the scale of the initial bound
(it does not grow as the bound shrinks), and ``s`` the fraction of the step's samples at which a
channel's quantizer sent a new value; every cost term lies in ``[0, 1]``. A step that ends the
episode (``terminated``) scores ``−w_failure`` and nothing else. Why: with
``w_alive > w_error + w_effort + w_transmissions`` (:attr:`RewardWeights.survival_pays`, true
of the defaults) every step inside the bound scores more than 0 ≥ ``−w_failure``, so every step
kept raises the return, and from any state staying inside the bound to the horizon scores more
than losing it at the next step, whatever the costs; across episodes, every kept episode of
``N`` steps out-scores every one that ends before step ``N (w_alive − w_error − w_effort −
w_transmissions)/(w_alive + w_margin)`` (docs/rl.md derives both). ``truncated``: the horizon
``T`` reached.

Difficulty (:data:`LEVELS`, :func:`at_level`): ``easy`` and ``medium`` widen the scenario's
final bound and shorten its horizon; ``paper`` is the scenario as given (for paper-I, the
paper's 0.05 and 200 s).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, fields
from typing import Any, NamedTuple

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..config import Scenario, load_config
from ..control.hull import reference_speed
from ..core.status import Status
from ..sim.machine import LoopMachine

__all__ = ["TrackingEnv", "TrackingVectorEnv", "RewardWeights", "InitialDistribution",
           "OBSERVATION_NAMES", "OBSERVATION_QUANTITIES", "Scales", "scales", "Level", "LEVELS",
           "at_level", "step_rewards", "RL_DEFAULTS"]

OBSERVATION_NAMES = ("x_e_body", "y_e_body", "R_e", "psi_e", "u", "v", "r", "xd_dot", "yd_dot",
                     "psi_d_dot", "b1", "R_n")
#: the kind of quantity of each observation, for its unit and its normalising scale
OBSERVATION_QUANTITIES = ("length", "length", "length", "angle", "speed", "speed", "rate",
                          "speed", "speed", "rate", "length", "ratio")
#: the normalised observation is clipped to ±this
OBS_CLIP = 10.0
#: where the bound b1 is in the (raw) observation
_B1 = OBSERVATION_NAMES.index("b1")
#: what ``gymnasium.make("usvtrack/Tracking-v0")``, ``gymnasium.make_vec`` and the SB3 adapter
#: take unless told otherwise (docs/rl.md): a decision every 10 samples, at which the paper's
#: law as a policy keeps the paper's bound, and the normalised float32 observation. A
#: :class:`TrackingEnv` built directly keeps the simulator's sample (``frame_skip = 1``) and the
#: raw observation, the loop's own numbers to the bit.
RL_DEFAULTS = {"frame_skip": 10, "observation": "normalised"}
OBSERVATIONS = ("raw", "normalised")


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
    U = reference_speed(s) or 0.1 * L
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
    """Weights of the reward's terms (the module docstring, docs/rl.md "Reward").

    A step inside the bound scores ``alive − error e − effort (a_u² + a_r²)/2 − transmissions s
    + margin (1 − R_n)``, each term in ``[0, 1]``; a step that ends the episode scores
    ``−failure``. All weights are finite and ≥ 0.
    """

    alive: float = 1.0
    error: float = 0.5
    effort: float = 0.1
    transmissions: float = 0.0
    margin: float = 0.0
    failure: float = 100.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not (isinstance(value, numbers.Real) and math.isfinite(value) and value >= 0):
                raise ValueError(f"RewardWeights.{f.name} must be a finite number >= 0; "
                                 f"got {value!r}")

    @property
    def survival_pays(self) -> bool:
        """``alive > error + effort + transmissions``: every step inside the bound then scores
        more than 0, so staying inside to the horizon out-scores every earlier end."""
        return self.alive > self.error + self.effort + self.transmissions


class Level(NamedTuple):
    """A difficulty level (:data:`LEVELS`): the final bound ``b_inf = b0/b_inf_divisor`` and
    the horizon ``T = horizon/l``, ``horizon`` time constants of the bound (15); each never
    harder than the scenario's own. ``None``: the scenario's own value."""

    b_inf_divisor: float | None
    horizon: float | None


#: the difficulty levels; for paper-I (b0 = 30, l = 0.1) ``easy`` is b_inf = 5, T = 30,
#: ``medium`` b_inf = 1, T = 60 and ``paper`` the paper's b_inf = 0.05, T = 200
LEVELS = {"easy": Level(6.0, 3.0), "medium": Level(30.0, 6.0), "paper": Level(None, None)}


def at_level(s: Scenario, level: str) -> Scenario:
    """Scenario ``s`` at difficulty ``level`` (:data:`LEVELS`): ``performance.b_inf`` the
    larger of the scenario's and ``b0/b_inf_divisor``, ``simulation.T`` the smaller of the
    scenario's and ``horizon/l``.

    Raises
    ------
    ValueError
        For a level not in :data:`LEVELS`.
    """
    if level not in LEVELS:
        raise ValueError(f"level must be one of {', '.join(map(repr, LEVELS))}; got {level!r}")
    lv, pf = LEVELS[level], s.performance
    changes = []
    if lv.b_inf_divisor is not None and pf.b0 / lv.b_inf_divisor > pf.b_inf:
        changes.append(("performance.b_inf", pf.b0 / lv.b_inf_divisor))
    if lv.horizon is not None and lv.horizon / pf.l < s.simulation.T:
        changes.append(("simulation.T", lv.horizon / pf.l))
    return s.set_all(changes) if changes else s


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
        Control samples per step (``gymnasium.make`` gives 10: :data:`RL_DEFAULTS`).
    initial : InitialDistribution or None
        The distribution of initial states (None: the scenario's own, every episode).
    reward : RewardWeights
    stop_at_bound : bool
        End an episode when R_n reaches 1.
    observation : {"raw", "normalised"}
        ``raw``: the numbers in the vessel's units (float64, unbounded); ``normalised``: each
        divided by its scale (:meth:`Scales.observation`: lengths by b1(0), angles by π, speeds
        by the reference's speed, rates by U/L), float32, clipped to ±10 (``gymnasium.make``
        gives ``normalised``: :data:`RL_DEFAULTS`).
    level : {"easy", "medium", "paper"}
        The difficulty (:func:`at_level`): ``paper``, the default, is the scenario as given.

    Raises
    ------
    ValueError
        For an argument outside its allowed values, naming the argument and those values.

    Examples
    --------
    >>> import usvtrack.envs, gymnasium
    >>> env = gymnasium.make("usvtrack/Tracking-v0", scenario="paper-I", level="easy")
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, obs.dtype, env.unwrapped.frame_skip, env.unwrapped.scenario.simulation.T
    ((12,), dtype('float32'), 10, 30.0)
    """

    metadata = {"render_modes": []}

    def __init__(self, scenario: Scenario | str = "paper-I", *, tau_u_max: float | None = None,
                 tau_r_max: float | None = None, frame_skip: int = 1,
                 initial: InitialDistribution | None = InitialDistribution(),
                 reward: RewardWeights = RewardWeights(), stop_at_bound: bool = True,
                 observation: str = "raw", level: str = "paper") -> None:
        _check_arguments(frame_skip, observation, reward)
        world = scenario if isinstance(scenario, Scenario) else load_config(scenario)
        self.level = level
        self.scenario = at_level(world, level)
        self.scales = scales(self.scenario)
        tau_u_max = self.scales.tau_u if tau_u_max is None else tau_u_max
        tau_r_max = self.scales.tau_r if tau_r_max is None else tau_r_max
        for name, value in (("tau_u_max", tau_u_max), ("tau_r_max", tau_r_max)):
            if not value > 0:
                raise ValueError(f"{name} must be a number > 0; got {value!r}")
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
        a = np.clip(np.asarray(action, dtype=float).reshape(1, 2), -1.0, 1.0)
        held = self.machine.hold(a[0, 0] * self.limits[0], a[0, 1] * self.limits[1],
                                 self.frame_skip)
        trans = np.array([held.transmissions], dtype=np.int64)
        obs, R_n = self._observe()
        obs, reward, terminated, finite = _outcome(obs[None], np.array([R_n]),
                                                   np.array([int(held.status)]), a, trans, self)
        truncated = not terminated[0] and self._k >= self.N
        status = Status(int(held.status)) if finite[0] else Status.DIVERGED
        return self.present(obs[0]), float(reward[0]), bool(terminated[0]), bool(truncated), \
            self._info(status, self._k, held.transmissions)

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


def _check_arguments(frame_skip: Any, observation: Any, reward: Any) -> None:
    """Raise ValueError for an argument of :class:`TrackingEnv` outside its allowed values."""
    if isinstance(frame_skip, bool) or not isinstance(frame_skip, numbers.Integral) \
            or frame_skip < 1:
        raise ValueError(f"frame_skip must be an integer >= 1; got {frame_skip!r}")
    if observation not in OBSERVATIONS:
        raise ValueError(f"observation must be one of {', '.join(map(repr, OBSERVATIONS))}; "
                         f"got {observation!r}")
    if not isinstance(reward, RewardWeights):
        raise ValueError(f"reward must be a RewardWeights; got {reward!r}")


def step_rewards(w: RewardWeights, R_n: np.ndarray, bound: np.ndarray, action: np.ndarray,
                 trans: np.ndarray, frame_skip: int, terminated: np.ndarray) -> np.ndarray:
    """The rewards of steps (the module docstring), one per row.

    Parameters
    ----------
    w : RewardWeights
    R_n : ndarray
        The true R_n at the step's end.
    bound : ndarray
        ``b1(t)/b1(0)`` at the step's end, so that ``R_n bound = R_e/b1(0)``.
    action : ndarray, shape (n, 2)
        The actions, clipped to ``[−1, 1]``.
    trans : ndarray, shape (n, 2)
        The samples of the step at which each channel's quantizer sent a new value.
    frame_skip : int
        The samples per step.
    terminated : ndarray of bool
        The steps that ended their episode.

    Returns
    -------
    ndarray
        ``alive − error e − effort (a_u² + a_r²)/2 − transmissions s + margin (1 − R_n)``,
        with ``e = min(R_n bound, 1)``, ``s = (n_u + n_r)/(2 frame_skip)`` and ``R_n`` capped
        at 10, for a step that did not end its episode; ``−failure`` for one that did.
    """
    R = np.where(terminated, 0.0, np.clip(np.nan_to_num(R_n, nan=10.0), 0.0, 10.0))
    error = np.minimum(R * np.where(terminated, 0.0, bound), 1.0)
    effort = 0.5 * (action[:, 0] * action[:, 0] + action[:, 1] * action[:, 1])
    sent = (trans[:, 0] + trans[:, 1]) / (2.0 * frame_skip)
    inside = (w.alive - w.error * error - w.effort * effort - w.transmissions * sent
              + w.margin * (1.0 - R))
    return np.where(terminated, -w.failure, inside)


def _outcome(obs: np.ndarray, R_n: np.ndarray, status: np.ndarray, action: np.ndarray,
             trans: np.ndarray, env: TrackingEnv):
    """``(obs, rewards, terminated, finite)`` of steps of ``env``'s world, one per row: a
    status other than ``OK`` or a non-finite observation or R_n ends the episode (a non-finite
    observation is then given as 0 or ±1e6)."""
    finite = np.isfinite(obs).all(axis=1) & np.isfinite(R_n)
    terminated = (status != int(Status.OK)) | ~finite
    obs = np.nan_to_num(obs, nan=0.0, posinf=1e6, neginf=-1e6)
    bound = obs[:, _B1] / env.scenario.b1_0
    rewards = step_rewards(env.weights, R_n, bound, action, trans, env.frame_skip, terminated)
    return obs, rewards, terminated, finite


class TrackingVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` independent copies of one world stepped together (Gymnasium's VectorEnv
    API; an episode that ends is reset at the next step, ``NEXT_STEP`` autoreset).

    One compiled call (``env_advance_many`` in ``usvtrack/sim/loop.py``) advances every copy
    over its ``frame_skip`` samples and computes all observations; rewards are vectorised
    (:func:`step_rewards`, the single environment's). Python runs per step, not per copy,
    except to reset a copy whose episode ended. ``kwargs`` are :class:`TrackingEnv`'s.
    """

    metadata = {"autoreset_mode": gym.vector.AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int, scenario: Scenario | str = "paper-I", **kwargs) -> None:
        from numba.typed import List

        if isinstance(num_envs, bool) or not isinstance(num_envs, numbers.Integral) \
                or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1; got {num_envs!r}")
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

    def _reset_copy(self, i: int, seed: int | None = None) -> np.ndarray:
        """Start copy ``i``'s next episode; its first observation as the agent gets it."""
        self.envs[i].reset(seed=seed)
        self._take(i)
        return self.envs[0].present(self._obs[i].copy())

    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict | None = None):
        """Start every copy's episode: copy ``i`` with ``seed + i`` (or ``seed[i]``)."""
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

    def _advance(self, actions) -> tuple[np.ndarray, ...]:
        """Every copy's step, without autoreset: ``(obs, rewards, terminated, truncated,
        status, transmissions)``, the observation as the agent gets it and ``status`` the
        :class:`usvtrack.Status` codes (``DIVERGED`` for a non-finite observation)."""
        e = self.envs[0]
        a = np.clip(np.asarray(actions, dtype=float).reshape(self.num_envs, 2), -1.0, 1.0)
        taus = a * np.array(e.limits)
        status = np.zeros(self.num_envs, dtype=np.int64)
        trans = np.zeros((self.num_envs, 2), dtype=np.int64)
        A = e._args
        e._loop.env_advance_many(self._ks, e.frame_skip, self._states, taus, A.case, A.Ts, A.N,
                                 A.k_win, self._obs, self._R_n, status, trans)
        obs, rew, term, finite = _outcome(self._obs, self._R_n, status, a, trans, e)
        status[~finite] = int(Status.DIVERGED)
        trunc = ~term & (self._ks >= e.N)
        return e.present(obs), rew, term, trunc, status, trans

    def info(self, i: int, status: int, trans: np.ndarray) -> dict[str, Any]:
        """Copy ``i``'s info as :class:`TrackingEnv` gives it (``t``, ``state``, ``status``,
        ``transmissions``) for a step that ended with ``status`` and ``trans``."""
        return {"t": int(self._ks[i]) * self.envs[0].Ts, "state": np.array(self._states[i][0]),
                "status": Status(int(status)).label,
                "transmissions": (int(trans[0]), int(trans[1]))}

    def step(self, actions):
        """Every copy's step; a copy whose episode ended at the previous step is reset instead
        (its reward 0, not terminated, not truncated)."""
        obs, rew, term, trunc, _status, trans = self._advance(actions)
        for i in np.flatnonzero(self._done):  # NEXT_STEP autoreset: this step resets them
            obs[i], rew[i], term[i], trunc[i] = self._reset_copy(i), 0.0, False, False
        self._done = term | trunc
        return obs, rew, term, trunc, {"transmissions": trans}
