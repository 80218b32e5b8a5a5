"""Sensors in a chain (``[sensor] kind = [...]``, models/combined.py) and what a learning agent
sees (usvtrack.envs through the scenario's sensor).

A chain's part measures what the part before it returned: a part with zero noise passes its
input through, so a chain with one silent part gives the other part's bits (a second
formulation of each); two parts drawing with one seed add independent noise (the variance of
the sum is the sum of the variances, not four times one); the TOML layout round-trips and a
bad key is one line naming its sub-table. The environment's observation is what the sensor
shows (the simulator's record of the measured state at the same samples), while its reward
and its verdicts stay on the true vessel.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import usvtrack
from usvtrack.core.component import MEASURED
from usvtrack.models.combined import chain_seed

SILENT_GAUSSIAN = [(f"sensor.gaussian.sigma_{c}", 0.0) for c in ("x", "y", "psi", "u", "v", "r")]
#: a GNSS receiver that passes its input through: a fix every sample, at once, exact
SILENT_GNSS = [("sensor.gnss.rate", 1000.0), ("sensor.gnss.latency", 0.0),
               ("sensor.gnss.sigma_pos", 0.0), ("sensor.gnss.sigma_psi", 0.0),
               ("sensor.gnss.bias_pos", 0.0), ("sensor.gnss.sigma_u", 0.0),
               ("sensor.gnss.sigma_v", 0.0), ("sensor.gnss.sigma_r", 0.0)]


def _open_loop(T: float = 10.0) -> usvtrack.Scenario:
    s = usvtrack.paper_scenario("I", quantizer="none")
    return s.replace(simulation=s.simulation.replace(T=T)).set_all([
        ("controller.name", "open-loop"), ("controller.tau_u", 0.05), ("controller.tau_r", 0.01)])


def _paper(T: float = 10.0) -> usvtrack.Scenario:
    s = usvtrack.paper_scenario("I")
    return s.replace(simulation=s.simulation.replace(T=T))


def _same(a, b, columns) -> None:
    for c in columns:
        np.testing.assert_array_equal(a[c], b[c], err_msg=c)


def test_a_chain_declares_the_measured_state_and_each_parts_own_signals():
    s = _paper().set("sensor.kind", ["gnss", "gaussian"])
    comp = s.component("sensor")
    assert comp.signal_names == MEASURED + ("gnss_bias_x", "gnss_bias_y", "gnss_bias_psi",
                                            "gnss_age", "gnss_lost")
    assert s.component_name("sensor") == ["gnss", "gaussian"]
    r = usvtrack.simulate(s)
    assert r.summary["sensor"] == ["gnss", "gaussian"]
    assert r.summary["rms_seen_position_error"] > 0.0


def test_a_silent_last_part_gives_the_first_parts_bits():
    """The paper's law, HLQ on, behind GNSS and then a Gaussian sensor with zero deviations:
    the same run as behind the GNSS sensor alone, to the bit (the first part keeps its seed)."""
    gnss = _paper().set_all([("sensor.kind", "gnss"), ("sensor.seed", 5),
                             ("sensor.dropout", 0.2)])
    chain = _paper().set("sensor.kind", ["gnss", "gaussian"]).set_all(
        [("sensor.gnss.seed", 5), ("sensor.gnss.dropout", 0.2)] + SILENT_GAUSSIAN)
    a, b = usvtrack.simulate(gnss), usvtrack.simulate(chain)
    _same(a, b, ("x", "y", "psi", "tau_u", "tau_r", *MEASURED, "gnss_bias_x", "gnss_lost"))
    drop = ("wall_time", "sensor", "rms_seen_position_error", "rms_seen_heading_error")
    assert {k: v for k, v in a.summary.items() if k not in drop} == \
        {k: v for k, v in b.summary.items() if k not in drop}
    assert a.summary["rms_seen_position_error"] == b.summary["rms_seen_position_error"]


def test_a_silent_first_part_passes_the_truth_to_the_second():
    gauss = _open_loop().set_all([("sensor.kind", "gaussian"), ("sensor.seed", 11)])
    chain = _open_loop().set("sensor.kind", ["gnss", "gaussian"]).set_all(
        SILENT_GNSS + [("sensor.gaussian.seed", 11)])
    # the Gaussian part is second: it draws from its seed mixed with its place
    mixed = gauss.set("sensor.seed", chain_seed(11, 1))
    a, b = usvtrack.simulate(mixed), usvtrack.simulate(chain)
    _same(a, b, ("x", "u", *MEASURED))


def test_two_parts_with_one_seed_add_independent_noise():
    """u_meas − u = σ ξ₁ + σ ξ₂: variance 2σ² for independent draws, 4σ² had both parts drawn
    the same ξ (the built-in sensors share their per-channel streams)."""
    sigma = 0.01
    chain = _open_loop(T=20.0).set("sensor.kind", ["gnss", "gaussian"]).set_all(
        [("sensor.seed", 3), ("sensor.gnss.sigma_u", sigma), ("sensor.gaussian.sigma_u", sigma)])
    assert chain.sensor.parts[0].seed == chain.sensor.parts[1].seed == 3
    r = usvtrack.simulate(chain)
    e = r["u_meas"] - r["u"]
    n = e.size  # 20 001 samples: the sample variance is within 3 % of its value (4.5 sd)
    assert n > 20_000
    assert abs(e.var() / (2 * sigma**2) - 1.0) < 0.05
    assert chain_seed(3, 0) == 3 and chain_seed(3, 1) != chain_seed(3, 2) != 3


def test_a_chain_round_trips_through_toml_and_runs_from_the_cli(tmp_path):
    s = _paper(T=2.0).set("sensor.kind", ["gnss", "gaussian"]).set("sensor.gnss.rate", 5.0)
    text = usvtrack.dumps(s)
    assert '[sensor]\nkind = ["gnss", "gaussian"]' in text and "[sensor.gnss]" in text
    assert usvtrack.loads(text) == s
    f = tmp_path / "chain.toml"
    f.write_text(text)
    p = subprocess.run([sys.executable, "-m", "usvtrack", "run", str(f), "--out",
                        str(tmp_path / "o"), "--no-figures"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    rerun = usvtrack.load_config(tmp_path / "o" / "config.toml")
    assert rerun.sensor == s.sensor


@pytest.mark.parametrize("text, field", [
    ('kind = ["gnss", "gnss"]', "sensor.kind"),
    ('kind = ["gnss", "sonar"]', "sensor.kind"),
    ('kind = ["gnss", "gaussian"]\n[sensor.gaussian]\nsigma_q = 1.0', "sensor.gaussian.sigma_q"),
    ('kind = ["gnss", "gaussian"]\n[sensor.gnss]\nrate = -1.0', "sensor.gnss.rate"),
    ('kind = ["gnss", "gaussian"]\nsigma_x = 1.0', "sensor.sigma_x"),
])
def test_a_bad_chain_is_one_line_naming_the_field(tmp_path, text, field):
    f = tmp_path / "bad.toml"
    f.write_text(f"[sensor]\n{text}\n")
    p = subprocess.run([sys.executable, "-m", "usvtrack", "run", str(f), "--out",
                        str(tmp_path / "o")], capture_output=True, text=True)
    assert p.returncode == 2 and p.stderr.count("\n") == 1, p.stderr
    assert field in p.stderr
    assert not (tmp_path / "o").exists()


# ------------------------------------------------------------------------- the agent's view
def _env(sensor: list, **kw):
    from usvtrack.envs import TrackingEnv

    s = _open_loop(T=2.0).set_all([("simulation.log_every", 1), *sensor])
    return TrackingEnv(s, tau_u_max=1.0, tau_r_max=1.0, initial=None, **kw), s


def test_the_agent_sees_what_the_sensor_shows_and_is_judged_on_the_truth():
    """frame_skip 1, the open-loop law's command as the action: the observation's ν is the
    record's measured ν of the simulator's run of the same scenario at every sample, the
    world's state is the record's true one, and the reward equals that of an agent behind the
    ideal sensor (the same true R_n and action)."""
    noisy = [("sensor.kind", "gaussian"), ("sensor.seed", 4), ("sensor.sigma_u", 0.02),
             ("sensor.sigma_r", 0.01)]
    env, s = _env(noisy)
    ideal, _ = _env([])
    r = usvtrack.simulate(s)
    obs, _ = env.reset(seed=0)
    obs_i, _ = ideal.reset(seed=0)
    action = np.array([0.05, 0.01])
    for k in range(200):
        assert obs[4] == r["u_meas"][k] and obs[6] == r["r_meas"][k], k
        assert obs_i[4] == r["u"][k]
        obs, rew, term, trunc, info = env.step(action)
        obs_i, rew_i, *_ = ideal.step(action)
        assert rew == rew_i and not term
        np.testing.assert_array_equal(info["state"][:6],
                                      [r[c][k + 1] for c in ("x", "y", "psi", "u", "v", "r")])


def test_the_vector_env_sees_what_the_single_env_sees():
    from usvtrack.envs import TrackingVectorEnv

    gnss = [("sensor.kind", "gnss"), ("sensor.dropout", 0.3), ("sensor.seed", 2)]
    single, s = _env(gnss, frame_skip=7)
    vec = TrackingVectorEnv(2, s, tau_u_max=1.0, tau_r_max=1.0, initial=None, frame_skip=7)
    o1, _ = single.reset(seed=0)
    ov, _ = vec.reset(seed=0)
    rng = np.random.default_rng(1)
    for _ in range(20):
        np.testing.assert_array_equal(ov[0], o1)
        np.testing.assert_array_equal(ov[1], o1)
        a = rng.uniform(-0.1, 0.1, size=2)
        o1, r1, *_ = single.step(a)
        ov, rv, *_ = vec.step(np.stack([a, a]))
        assert rv[0] == r1 == rv[1]


def test_a_plug_in_sensor_takes_its_place_in_a_chain(tmp_path):
    """A user's compass (tests/plugins/compass.py, selected as "compass:Compass") after a GNSS
    receiver that passes its input through: the law reads the true state with the compass's
    deviation added to the heading, exactly; the record names the plug-in's own signal."""
    plugins = str(Path(__file__).parent / "plugins")
    f = tmp_path / "s.toml"
    silent = "\n".join(f"{k.split('.')[-1]} = {v}" for k, v in SILENT_GNSS)
    f.write_text(f'[simulation]\nT = 2.0\nlog_every = 1\n[sensor]\nkind = ["gnss", '
                 f'"compass:Compass"]\n[sensor.gnss]\n{silent}\n'
                 '[sensor."compass:Compass"]\ndeviation = 0.02\n')
    p = subprocess.run([sys.executable, "-m", "usvtrack", "run", str(f), "--out",
                        str(tmp_path / "o"), "--no-figures"], capture_output=True, text=True,
                       env={**os.environ, "PYTHONPATH": plugins})
    assert p.returncode == 0, p.stderr
    import pandas as pd

    d = pd.read_parquet(tmp_path / "o" / "timeseries.parquet")
    assert "compass_psi" in d.columns
    np.testing.assert_array_equal(d["psi_meas"], d["psi"] + 0.02)
    np.testing.assert_array_equal(d["x_meas"], d["x"])
    np.testing.assert_array_equal(d["compass_psi"], d["psi_meas"])
