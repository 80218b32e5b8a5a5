"""What docs/rl.md promises of the defaults an RL user gets: the registered frame_skip at which
the paper's law as a policy keeps the paper's bound, the normalised observation, the
difficulty levels and their numbers, arguments outside their allowed values refused by name,
and the package importing without Stable-Baselines3."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

import usvtrack  # noqa: E402
import usvtrack.envs  # noqa: E402
from usvtrack.envs import (  # noqa: E402
    LawPolicy,
    TrackingEnv,
    TrackingVectorEnv,
    at_level,
    run_episode,
)


def test_gymnasium_makes_what_an_rl_user_trains_on_and_the_class_keeps_the_sample():
    env = gymnasium.make("usvtrack/Tracking-v0")
    obs, _ = env.reset(seed=0)
    assert env.unwrapped.frame_skip == 10 and obs.dtype == np.float32
    assert env.observation_space.contains(obs)
    direct = TrackingEnv()
    assert direct.frame_skip == 1 and direct.reset(seed=0)[0].dtype == np.float64


def test_the_papers_law_keeps_the_papers_bound_at_the_default_frame_skip():
    """docs/rl.md's claim on three of its ten seeds: paper-I at the paper level (b_inf = 0.05,
    200 s), the registered frame_skip (10), the law sampled every 10 ms with its commands
    clipped to the action box: the bound kept to the horizon. At frame_skip 25 the same law
    loses it within 15 s from the same starts."""
    env = gymnasium.make("usvtrack/Tracking-v0", scenario="paper-I").unwrapped
    assert env.scenario.performance.b_inf == 0.05
    for seed in range(3):
        e = run_episode(env, LawPolicy(env), seed)
        assert e.kept and e.t == pytest.approx(200.0), (seed, e)
    coarse = gymnasium.make("usvtrack/Tracking-v0", scenario="paper-I", frame_skip=25).unwrapped
    for seed in range(3):
        e = run_episode(coarse, LawPolicy(coarse), seed)
        assert not e.kept and e.t < 15.0, (seed, e)


@pytest.mark.parametrize("level, b_inf, T", [("easy", 5.0, 30.0), ("medium", 1.0, 60.0),
                                             ("paper", 0.05, 200.0)])
def test_each_level_sets_the_documented_bound_and_horizon_of_paper_I(level, b_inf, T):
    """docs/rl.md's table, and the loop runs them: no thrust with the bound not ending the
    episode reaches exactly T/(10 Ts) steps, and its last observed bound is (15) at T."""
    s = usvtrack.paper_scenario("I")
    at = at_level(s, level)
    assert (at.performance.b_inf, at.simulation.T) == (b_inf, T)
    env = TrackingEnv(s, frame_skip=10, level=level, stop_at_bound=False)
    env.reset(seed=0)
    steps, trunc = 0, False
    while not trunc:
        obs, _r, term, trunc, info = env.step(np.zeros(2))
        steps += 1
        assert not term
    assert steps == round(T / 0.01) and info["t"] == pytest.approx(T)
    assert obs[10] == pytest.approx((30.0 - b_inf) * math.exp(-0.1 * T) + b_inf, rel=1e-12)


def test_a_level_never_makes_a_scenario_harder():
    """A scenario whose own final bound is wider, or horizon shorter, than a level's keeps it."""
    s = usvtrack.paper_scenario("I").set_all([("performance.b_inf", 8.0),
                                              ("simulation.T", 20.0)])
    easy = at_level(s, "easy")
    assert (easy.performance.b_inf, easy.simulation.T) == (8.0, 20.0)
    medium = at_level(s.set("performance.b_inf", 0.5), "medium")
    assert (medium.performance.b_inf, medium.simulation.T) == (1.0, 20.0)


@pytest.mark.parametrize("kwargs, name, allowed", [
    (dict(level="hard"), "level", "'easy', 'medium', 'paper'"),
    (dict(observation="scaled"), "observation", "'raw', 'normalised'"),
    (dict(frame_skip=0), "frame_skip", "an integer >= 1"),
    (dict(frame_skip=2.5), "frame_skip", "an integer >= 1"),
    (dict(frame_skip=True), "frame_skip", "an integer >= 1"),
    (dict(tau_u_max=-1.0), "tau_u_max", "a number > 0"),
    (dict(tau_r_max=0.0), "tau_r_max", "a number > 0"),
    (dict(reward={"alive": 1.0}), "reward", "a RewardWeights"),
])
def test_an_argument_outside_its_values_is_refused_by_name(kwargs, name, allowed):
    with pytest.raises(ValueError) as err:
        TrackingEnv("paper-I", **kwargs)
    msg = str(err.value)
    assert msg.startswith(f"{name} must be") and allowed in msg and "got" in msg, msg
    with pytest.raises(ValueError, match=f"^{name} must be"):
        TrackingVectorEnv(2, "paper-I", **kwargs)
    with pytest.raises(ValueError, match="^num_envs must be an integer >= 1; got 0"):
        TrackingVectorEnv(0, "paper-I")


def test_the_package_imports_without_sb3_and_the_adapter_says_what_to_install():
    """SB3 blocked (as where the sb3 extra is not installed): usvtrack.envs and the adapter's
    module import (the registry's every-module checks import them) and make the environments;
    making the adapter raises ImportError naming the extra."""
    code = ("import sys; sys.modules['stable_baselines3'] = None\n"
            "import usvtrack.envs, usvtrack.envs.sb3\n"
            "usvtrack.envs.TrackingEnv('paper-I', level='easy').reset(seed=0)\n"
            "try:\n"
            "    usvtrack.envs.SB3VecEnv(2, 'paper-I')\n"
            "except ImportError as e:\n"
            "    print(e)\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert "pip install 'usvtrack[sb3]'" in p.stdout
