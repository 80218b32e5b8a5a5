"""Gymnasium environments (``pip install usvtrack[rl]``).

Importing this package registers ``usvtrack/Tracking-v0`` (:class:`TrackingEnv`), so that
``gymnasium.make("usvtrack/Tracking-v0", scenario="paper-I", level="easy")`` works; a vectorised
version is :class:`TrackingVectorEnv`, also made by ``gymnasium.make_vec("usvtrack/Tracking-v0",
num_envs=N, vectorization_mode="vector_entry_point")``. What Gymnasium makes takes
:data:`RL_DEFAULTS` unless told otherwise (a decision every 10 samples, the normalised float32
observation); the classes built directly keep the simulator's sample and the raw observation.
:class:`usvtrack.envs.sb3.SB3VecEnv` (also ``usvtrack.envs.SB3VecEnv``) is the vector
environment as a Stable-Baselines3 ``VecEnv`` (``pip install usvtrack[sb3]``), with
:data:`RL_DEFAULTS` too. :class:`LawPolicy` is a scenario's own law as a policy. docs/rl.md
says what is observed, in which units, how actions are scaled, what the reward is and what
each level asks.
"""

import gymnasium

from .policies import LawPolicy, constant_policy, run_episode
from .tracking import (
    LEVELS,
    OBSERVATION_NAMES,
    OBSERVATION_QUANTITIES,
    RL_DEFAULTS,
    InitialDistribution,
    Level,
    RewardWeights,
    Scales,
    TrackingEnv,
    TrackingVectorEnv,
    at_level,
    scales,
    step_rewards,
)

__all__ = ["TrackingEnv", "TrackingVectorEnv", "RewardWeights", "InitialDistribution",
           "OBSERVATION_NAMES", "OBSERVATION_QUANTITIES", "Scales", "scales", "Level", "LEVELS",
           "at_level", "step_rewards", "RL_DEFAULTS", "LawPolicy", "constant_policy",
           "run_episode"]

if "usvtrack/Tracking-v0" not in gymnasium.registry:
    gymnasium.register(id="usvtrack/Tracking-v0", entry_point="usvtrack.envs:TrackingEnv",
                       vector_entry_point="usvtrack.envs:TrackingVectorEnv",
                       kwargs=dict(RL_DEFAULTS))


def __getattr__(name: str):
    """``SB3VecEnv`` on first use, so that this package imports without Stable-Baselines3."""
    if name == "SB3VecEnv":
        from .sb3 import SB3VecEnv

        return SB3VecEnv
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
