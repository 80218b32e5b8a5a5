"""Gymnasium environments (``pip install usvtrack[rl]``).

Importing this package registers ``usvtrack/Tracking-v0`` (:class:`TrackingEnv`), so that
``gymnasium.make("usvtrack/Tracking-v0", scenario="paper-I")`` works; a vectorised version is
:class:`TrackingVectorEnv`.
"""

import gymnasium

from .tracking import (
    OBSERVATION_NAMES,
    InitialDistribution,
    RewardWeights,
    TrackingEnv,
    TrackingVectorEnv,
)

__all__ = ["TrackingEnv", "TrackingVectorEnv", "RewardWeights", "InitialDistribution",
           "OBSERVATION_NAMES"]

if "usvtrack/Tracking-v0" not in gymnasium.registry:
    gymnasium.register(id="usvtrack/Tracking-v0", entry_point="usvtrack.envs:TrackingEnv")
