"""The Stable-Baselines3 adapter (usvtrack.envs.sb3, the ``sb3`` extra): step for step what
SB3's own DummyVecEnv of single environments gives, and usable by SB3's wrappers and PPO.
Skipped where SB3 is not installed."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("gymnasium")
pytest.importorskip("stable_baselines3")

from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: E402

import usvtrack  # noqa: E402
from usvtrack.envs import RL_DEFAULTS, TrackingEnv  # noqa: E402
from usvtrack.envs.sb3 import SB3VecEnv  # noqa: E402


def _world():
    """A short horizon (1 s, 100 steps) and a bound that shrinks to 10 in ~3 s: under random
    actions some episodes lose the bound, others reach the horizon."""
    return usvtrack.paper_scenario("I").set_all([("performance.l", 1.0),
                                                 ("performance.b_inf", 10.0),
                                                 ("simulation.T", 1.0)])


def test_the_adapter_is_sb3s_dummy_vec_env_of_single_environments():
    """Three copies, seeded alike, 400 steps of seeded random actions: the same observations,
    rewards, dones, infos (t, state, status, transmissions, TimeLimit.truncated) and terminal
    observations, through autoresets of both kinds (the horizon and the bound lost)."""
    s, n = _world(), 3
    ours = SB3VecEnv(n, s)
    theirs = DummyVecEnv([lambda: TrackingEnv(s, **RL_DEFAULTS) for _ in range(n)])
    assert ours.seed(3) == theirs.seed(3)
    np.testing.assert_array_equal(ours.reset(), theirs.reset())
    rng = np.random.default_rng(0)
    ends = {True: 0, False: 0}
    for _ in range(400):
        a = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        (o1, r1, d1, i1), (o2, r2, d2, i2) = ours.step(a), theirs.step(a)
        assert o1.dtype == o2.dtype == np.float32 and r1.dtype == r2.dtype
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(r1, r2)
        np.testing.assert_array_equal(d1, d2)
        for a_info, b_info in zip(i1, i2, strict=True):
            assert a_info.keys() == b_info.keys()
            for key, value in a_info.items():
                np.testing.assert_array_equal(value, b_info[key], err_msg=key)
        for i in np.flatnonzero(d1):
            ends[i1[i]["TimeLimit.truncated"]] += 1
    assert ends[True] >= 3 and ends[False] >= 3, ends
    np.testing.assert_array_equal(ours.get_attr("t"), theirs.get_attr("t"))


def test_sb3s_normalising_wrapper_and_ppo_take_the_adapter():
    """What the issue found failing on the Gymnasium vector env: VecNormalize resets it and
    PPO collects and trains on it (one short rollout)."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    venv = VecNormalize(VecMonitor(SB3VecEnv(2, _world())))
    venv.seed(0)
    assert venv.reset().shape == (2, 12)
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=0,
                device="cpu").learn(128)
    assert model.num_timesteps == 128
