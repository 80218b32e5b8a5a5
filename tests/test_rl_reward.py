"""What docs/rl.md "Reward" promises: tracking to the horizon out-scores ending early (the
paper's law as a policy > no thrust > full astern on seeded episodes), each term is what the
formula says on the true geometry, and the failing step scores −w_failure alone."""

from __future__ import annotations

import math

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

import usvtrack  # noqa: E402
import usvtrack.envs  # noqa: E402
from usvtrack.envs import (  # noqa: E402
    LawPolicy,
    RewardWeights,
    TrackingEnv,
    constant_policy,
    run_episode,
)

SEEDS = range(6)


@pytest.mark.parametrize("level, T", [("easy", None), ("paper", 30.0)])
def test_the_papers_law_outscores_no_thrust_which_outscores_full_astern(level, T):
    """Six seeded starts of the default distribution, the registered defaults (frame_skip 10),
    30 s: at the easy level (b_inf = 5) and at the paper's bound (b_inf = 0.05). The law keeps
    the bound on every seed and out-scores both constant actions on each; no thrust
    out-scores full astern on the mean (full astern leaves the reference sooner on most
    starts, not on all)."""
    s = usvtrack.paper_scenario("I")
    s = s if T is None else s.set("simulation.T", T)
    env = gymnasium.make("usvtrack/Tracking-v0", scenario=s, level=level)
    assert env.unwrapped.frame_skip == 10 and env.unwrapped.scenario.simulation.T == 30.0
    law = LawPolicy(env)
    played = {name: [run_episode(env, p, seed) for seed in SEEDS] for name, p in (
        ("law", law), ("zero", constant_policy((0.0, 0.0))),
        ("astern", constant_policy((-1.0, 0.0))))}
    assert all(e.kept for e in played["law"])
    assert not any(e.kept for e in played["zero"] + played["astern"])
    for law_e, zero_e, astern_e in zip(*played.values(), strict=True):
        assert law_e.ret > max(zero_e.ret, astern_e.ret)
    mean = {name: np.mean([e.ret for e in eps]) for name, eps in played.items()}
    assert mean["law"] > mean["zero"] > mean["astern"], mean


def _bound(s, t: float) -> float:
    """(15), written out here: b1(t) = (b0 − b_inf) exp(−l t) + b_inf."""
    p = s.performance
    return (p.b0 - p.b_inf) * math.exp(-p.l * t) + p.b_inf


def test_a_step_inside_the_bound_scores_the_documented_terms():
    """The raw environment, seeded random actions, every weight in use: each step's reward is
    alive − error R_e/b1(0) − effort (a_u² + a_r²)/2 − transmissions (n_u + n_r)/(2 frame_skip)
    + margin (1 − R_e/b1(t)), with R_e from the true positions of the vessel and the
    reference (info["state"]) and b1 from (15)."""
    s = usvtrack.paper_scenario("I").set("simulation.T", 3.0)
    w = RewardWeights(alive=2.0, error=0.7, effort=0.3, transmissions=0.2, margin=0.4)
    env = TrackingEnv(s, frame_skip=10, reward=w)
    env.reset(seed=2)
    rng = np.random.default_rng(0)
    sent = 0
    while True:
        a = rng.uniform(-1, 1, 2)
        _o, r, term, trunc, info = env.step(a)
        assert not term
        x, y, _psi, _u, _v, _r, x_d, y_d, _psi_d = info["state"]
        R_e = math.hypot(x_d - x, y_d - y)
        n = sum(info["transmissions"])
        sent += n
        expected = (2.0 - 0.7 * R_e / 30.0 - 0.3 * (a @ a) / 2 - 0.2 * n / 20
                    + 0.4 * (1 - R_e / _bound(s, info["t"])))
        assert r == pytest.approx(expected, rel=1e-12, abs=1e-12)
        if trunc:
            break
    assert sent > 0  # the transmissions term was exercised


def test_the_failing_step_scores_minus_failure_and_every_step_inside_more_than_zero():
    """No thrust at the easy level: every step before the bound is lost scores > 0 (the
    survival term pays more than the costs can take: survival_pays), the step that loses it
    scores −w_failure and nothing else; the return is then the episode's length less its
    costs, each step's at most w_error + w_effort."""
    w = RewardWeights()
    assert w.survival_pays and not RewardWeights(alive=0.6).survival_pays
    env = TrackingEnv("paper-I", frame_skip=10, level="easy")
    env.reset(seed=0)
    rewards = []
    while True:
        _o, r, term, trunc, info = env.step(np.zeros(2, dtype=np.float32))
        rewards.append(r)
        if term or trunc:
            break
    assert term and info["status"] == "pp_violated"
    assert rewards[-1] == -w.failure
    inside = np.array(rewards[:-1])
    assert inside.size > 100 and (inside > 0).all() and (inside <= w.alive).all()
    assert (inside >= w.alive - w.error - w.effort).all()


@pytest.mark.parametrize("field, value", [("alive", -1.0), ("failure", math.inf),
                                          ("effort", math.nan), ("error", "1")])
def test_reward_weights_refuse_what_is_not_a_finite_number_at_least_zero(field, value):
    with pytest.raises(ValueError, match=f"RewardWeights.{field} must be a finite number"):
        RewardWeights(**{field: value})
