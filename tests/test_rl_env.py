"""What docs/rl.md promises of the Gymnasium environment: action scales derived from the
scenario (closed form on the paper's vessel, the thrusters' limits on the real ones), a
normalised float32 observation, transmissions that count what a run's summary counts,
Gymnasium's vector entry point, and the example refusing a meaningless argument. The reward:
tests/test_rl_reward.py; the defaults and levels: tests/test_rl_defaults.py; the SB3 adapter:
tests/test_rl_sb3.py."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

import usvtrack  # noqa: E402
import usvtrack.envs  # noqa: E402
from usvtrack.envs import TrackingEnv, TrackingVectorEnv, scales  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def test_the_paper_vessels_action_scale_is_its_closed_form():
    """No limits on paper-I: τ_u = m11 2U/(L/U) + d11(2U) 2U with d11(u) = d_u + d_u2|u| +
    d_u3 u² (Table 1) at U = U_d = 0.5, L = 1 ship length, and τ_r = 4 m33 (π/2) (2U/L)²."""
    s = usvtrack.paper_scenario("I")
    v, U = s.vessel, s.reference.U_d
    sc = scales(s)
    d11 = v.d_u + v.d_u2 * 2 * U + v.d_u3 * (2 * U) ** 2
    assert sc.tau_u == pytest.approx(v.m11 * 2 * U / (1.0 / U) + d11 * 2 * U, rel=1e-12)
    assert sc.tau_r == pytest.approx(4 * v.m33 * (math.pi / 2) * (2 * U) ** 2, rel=1e-12)
    assert sc.source_u.startswith("derived") and sc.speed == U and sc.length == s.b1_0


@pytest.mark.parametrize("law", ["paper", "robust"])
def test_the_papers_laws_as_policies_keep_the_bound_at_the_default_scales(law):
    """docs/rl.md's claim: at the derived scales, frame_skip 10, the law's commands clipped to
    the action box, paper-I from three seeded starts of the default distribution (up to 20 m
    away), 60 s: the bound kept every time (the previous scales, 0.125 in surge, lost it
    twice in three)."""
    from usvtrack.sim.machine import ControllerMachine

    cfg = usvtrack.paper_scenario("I", controller=law).set("simulation.T", 60.0)
    for seed in range(3):
        env = TrackingEnv(cfg, frame_skip=10)
        env.reset(seed=seed)
        machine = ControllerMachine(cfg)
        cs = machine.init(env.t, env.state)
        while True:
            (tu, tr), cs, _sig, _st = machine.step(env.t, env.Ts, env.state, cs)
            a = np.clip([tu / env.limits[0], tr / env.limits[1]], -1.0, 1.0)
            _o, _r, term, trunc, info = env.step(a.astype(np.float32))
            if term or trunc:
                break
        assert info["status"] == "ok" and trunc, (law, seed, info["status"], env.t)


def test_real_vessels_take_their_thrusters_limits_and_the_actuator_wins():
    otter = usvtrack.load_config("otter-waypoints-gauss-markov")
    sc = scales(otter)
    assert (sc.tau_u, sc.tau_r) == otter.command_limits()
    assert sc.source_u == "thrusters 'otter'"
    limited = usvtrack.paper_scenario("I").set("actuator.tau_u_max", 0.3)
    sc = scales(limited)
    assert sc.tau_u == 0.3 and sc.source_u == "actuator limit"
    assert sc.source_r.startswith("derived")
    env = TrackingEnv(limited)
    assert env.limits == (0.3, sc.tau_r)
    assert env.action_space.dtype == np.float32


def test_the_normalised_observation_is_the_raw_one_over_its_scales():
    s = usvtrack.paper_scenario("I").set("simulation.T", 2.0)
    raw = TrackingEnv(s, frame_skip=10)
    norm = TrackingEnv(s, frame_skip=10, observation="normalised")
    o_raw, _ = raw.reset(seed=3)
    o_norm, _ = norm.reset(seed=3)
    scale = norm.scales.observation()
    rng = np.random.default_rng(0)
    for _ in range(20):
        assert o_norm.dtype == np.float32 and norm.observation_space.contains(o_norm)
        np.testing.assert_allclose(o_norm, np.clip(o_raw / scale, -10, 10), rtol=1e-6,
                                   atol=1e-6)
        a = rng.uniform(-1, 1, 2).astype(np.float32)
        o_raw, r1, *_ = raw.step(a)
        o_norm, r2, *_ = norm.step(a)
        assert r1 == r2  # the reward does not depend on how the agent sees
    with pytest.raises(ValueError, match="observation"):
        TrackingEnv(s, observation="scaled")


def test_transmissions_count_what_the_runs_summary_counts():
    """The open-loop law's command held by an agent over an episode: the sum of
    info['transmissions'] equals simulate's transmissions_u, transmissions_r (HLQ on)."""
    s = usvtrack.paper_scenario("I").set_all([
        ("controller.name", "open-loop"), ("controller.tau_u", 0.05), ("controller.tau_r", 0.01),
        ("simulation.T", 5.0)])
    r = usvtrack.simulate(s)
    env = TrackingEnv(s, tau_u_max=1.0, tau_r_max=1.0, initial=None, frame_skip=10,
                      stop_at_bound=False)
    env.reset(seed=0)
    total = np.zeros(2, dtype=int)
    while True:
        _o, _r, term, trunc, info = env.step(np.array([0.05, 0.01]))
        total += info["transmissions"]
        if term or trunc:
            break
    assert tuple(total) == (r.summary["transmissions_u"], r.summary["transmissions_r"])


def test_gymnasium_makes_the_vector_env_from_its_entry_point():
    """With the registered defaults (docs/rl.md: the normalised float32 observation)."""
    kw = dict(scenario=usvtrack.paper_scenario("I").set("simulation.T", 2.0), frame_skip=10)
    envs = gymnasium.make_vec("usvtrack/Tracking-v0", num_envs=3,
                              vectorization_mode="vector_entry_point", **kw)
    own = TrackingVectorEnv(3, observation="normalised", **kw)
    o1, _ = envs.reset(seed=5)
    o2, _ = own.reset(seed=5)
    assert o1.dtype == np.float32
    np.testing.assert_array_equal(o1, o2)
    a = np.full((3, 2), 0.1, dtype=np.float32)
    s1, s2 = envs.step(a), own.step(a)
    for x, y in zip(s1[:4], s2[:4], strict=True):
        np.testing.assert_array_equal(x, y)
    assert s1[4]["transmissions"].shape == (3, 2)
    envs.close()


@pytest.mark.parametrize("arg", ["--episodes", "--horizon"])
def test_the_random_search_example_refuses_zero_in_one_line(arg, tmp_path):
    p = subprocess.run([sys.executable, str(ROOT / "examples" / "rl_random_search.py"), arg,
                        "0"], capture_output=True, text=True, cwd=tmp_path)
    assert p.returncode == 2 and p.stderr.strip().count("\n") == 0, p.stderr
    assert arg in p.stderr and ("must be" in p.stderr)
