"""Policies that need no learning, to measure an environment and a learner against.

:class:`LawPolicy` is a scenario's own law (the paper's, by default on paper-I) acting through
the environment's action box; :func:`constant_policy` holds one action (``(0, 0)``: no thrust;
``(−1, 0)``: full astern). :func:`run_episode` plays one seeded episode of any policy.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from ..config import Scenario
from ..sim.machine import ControllerMachine

__all__ = ["LawPolicy", "constant_policy", "run_episode", "Episode"]

Policy = Callable[[np.ndarray], np.ndarray]


class LawPolicy:
    """A scenario's own law as a policy of a :class:`~usvtrack.envs.TrackingEnv`.

    At each step the law runs at the environment's current sample as the loop's controller
    would (:class:`usvtrack.sim.machine.ControllerMachine`: the same sensor, reference and
    bound), sampled at the decision interval — its own state advanced by ``frame_skip Ts`` —
    and its commands, divided by the environment's ``tau_u_max``, ``tau_r_max`` and clipped to
    ``[−1, 1]``, are the action. At an episode's first sample it starts from its initial state.

    Parameters
    ----------
    env : TrackingEnv
        The environment (or a wrapper of it) whose state the law reads.
    scenario : Scenario, optional
        The law's scenario: the environment's world with the law in its controller slot
        (default: the environment's scenario, whose controller for paper-I is the paper's).
    """

    def __init__(self, env: Any, scenario: Scenario | None = None) -> None:
        self.env = env.unwrapped
        self.machine = ControllerMachine(self.env.scenario if scenario is None else scenario)
        self._cs: np.ndarray | None = None

    def __call__(self, obs: np.ndarray | None = None) -> np.ndarray:
        """The action at the environment's current sample (``obs`` is not read)."""
        env = self.env
        if self._cs is None or env.machine.k == 0:
            self._cs = self.machine.init(env.t, env.state)
        (tau_u, tau_r), self._cs, _signals, _status = self.machine.step(
            env.t, env.Ts * env.frame_skip, env.state, self._cs)
        a = np.clip([tau_u / env.limits[0], tau_r / env.limits[1]], -1.0, 1.0)
        return a.astype(np.float32)


def constant_policy(action: tuple[float, float]) -> Policy:
    """The policy that always takes ``action`` (float32)."""
    a = np.asarray(action, dtype=np.float32)

    def policy(obs: np.ndarray | None = None) -> np.ndarray:
        return a.copy()

    return policy


class Episode(NamedTuple):
    """One played episode: its return, steps, end time, the status it ended with and whether
    it reached the horizon inside the bound."""

    ret: float
    steps: int
    t: float
    status: str
    kept: bool


def run_episode(env: Any, policy: Policy, seed: int) -> Episode:
    """Play one episode of ``policy`` on ``env`` from ``reset(seed=seed)``.

    Returns
    -------
    Episode
        ``kept`` is true when the episode was truncated at the horizon with status ``ok``.
    """
    obs, _info = env.reset(seed=seed)
    ret, steps = 0.0, 0
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        ret += float(reward)
        steps += 1
        if terminated or truncated:
            return Episode(ret, steps, float(info["t"]), info["status"],
                           bool(truncated and info["status"] == "ok"))
