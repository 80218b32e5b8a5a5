"""Gymnasium environments (``pip install usvtrack[rl]``).

Importing this package registers ``usvtrack/Tracking-v0`` (:class:`TrackingEnv`), so that
``gymnasium.make("usvtrack/Tracking-v0", scenario="paper-I")`` works; a vectorised version is
:class:`TrackingVectorEnv`, also made by ``gymnasium.make_vec("usvtrack/Tracking-v0", num_envs=N,
vectorization_mode="vector_entry_point")``. docs/rl.md says what is observed, in which units,
how actions are scaled and what the reward is.
"""

import gymnasium

from .tracking import (
    OBSERVATION_NAMES,
    OBSERVATION_QUANTITIES,
    InitialDistribution,
    RewardWeights,
    Scales,
    TrackingEnv,
    TrackingVectorEnv,
    scales,
)

__all__ = ["TrackingEnv", "TrackingVectorEnv", "RewardWeights", "InitialDistribution",
           "OBSERVATION_NAMES", "OBSERVATION_QUANTITIES", "Scales", "scales"]

if "usvtrack/Tracking-v0" not in gymnasium.registry:
    gymnasium.register(id="usvtrack/Tracking-v0", entry_point="usvtrack.envs:TrackingEnv",
                       vector_entry_point="usvtrack.envs:TrackingVectorEnv")
