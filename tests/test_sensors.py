"""The sensor slot: what the controller sees. The ideal sensor is the true state to the bit; the
Gaussian sensor's noise has the declared statistics and is independent of a disturbance drawn
with the same seed; the GNSS sensor's fixes arrive on the schedule its rate and latency give
(closed form), its dropouts have their probability and its bias is the Gauss-Markov process it
claims; the law reads the measurement while the bound judges the true vessel; every path gives
the same bits."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

import usvtrack
from usvtrack.core.jit import python_twin
from usvtrack.models.gauss_markov import normal
from usvtrack.sim.batch import simulate_batch

SIGMA = {"x": 0.03, "y": 0.02, "psi": 0.01, "u": 0.004, "v": 0.003, "r": 0.002}
CHANNELS = ("x", "y", "psi", "u", "v", "r")


def _open_loop(T: float = 20.0) -> usvtrack.Scenario:
    """The paper's vessel under a constant command (a cheap law: the sensor is what is tested)."""
    s = usvtrack.paper_scenario("I", quantizer="none")
    return s.replace(simulation=s.simulation.replace(T=T)).set_all([
        ("controller.name", "open-loop"), ("controller.tau_u", 0.05), ("controller.tau_r", 0.01)])


def _gaussian(s: usvtrack.Scenario, seed: int = 7, **sigma: float) -> usvtrack.Scenario:
    sig = {**SIGMA, **sigma}
    return s.set_all([("sensor.kind", "gaussian"), ("sensor.seed", seed)]
                     + [(f"sensor.sigma_{c}", sig[c]) for c in CHANNELS])


def _residuals(r) -> dict[str, np.ndarray]:
    return {c: r[f"{c}_meas"] - r[c] for c in CHANNELS}


# ---------------------------------------------------------------------------------- the ideal
def test_the_default_sensor_is_ideal_and_records_nothing():
    s = usvtrack.paper_scenario("I")
    assert s.component_name("sensor") == "ideal"
    r = usvtrack.simulate(s.replace(simulation=s.simulation.replace(T=1.0)))
    assert not any(n.endswith("_meas") for n in r.names)
    assert r.summary["sensor"] == "ideal"
    assert r.summary["rms_seen_position_error"] == 0.0
    assert r.summary["rms_seen_heading_error"] == 0.0


@pytest.mark.parametrize("name", ["paper-I", "otter-waypoints-gauss-markov"])
def test_a_noiseless_gaussian_sensor_gives_the_ideal_bits(name):
    """x + 0·ξ = x: the measured path through the sensor changes nothing, on the paper's law with
    the HLQ and on the Otter's world (a second formulation of the ideal sensor)."""
    s = usvtrack.load_config(name)
    s = s.replace(simulation=s.simulation.replace(T=min(s.simulation.T, 30.0)))
    ideal = usvtrack.simulate(s)
    zero = usvtrack.simulate(_gaussian(s, **{c: 0.0 for c in CHANNELS}))
    assert ideal.status == zero.status and ideal.summary["samples"] == zero.summary["samples"]
    for n in ideal.names:
        np.testing.assert_array_equal(ideal[n], zero[n], err_msg=n)
    for c in CHANNELS:
        np.testing.assert_array_equal(zero[f"{c}_meas"], zero[c])
    keep = {k: v for k, v in ideal.summary.items() if k not in ("sensor", "wall_time")}
    assert keep == {k: v for k, v in zero.summary.items() if k not in ("sensor", "wall_time")}


@pytest.mark.slow
def test_every_preset_with_a_noiseless_sensor_gives_its_ideal_bits():
    from usvtrack.config import PRESETS

    for name in PRESETS:
        s = usvtrack.load_config(name)
        ideal, zero = usvtrack.simulate(s), usvtrack.simulate(
            _gaussian(s, **{c: 0.0 for c in CHANNELS}))
        assert ideal.status == zero.status, name
        for n in ideal.names:
            np.testing.assert_array_equal(ideal[n], zero[n], err_msg=f"{name}: {n}")


# ------------------------------------------------------------------------------- the Gaussian
@pytest.fixture(scope="module")
def noisy():
    return usvtrack.simulate(_gaussian(_open_loop()))


def test_gaussian_noise_has_its_declared_mean_and_deviation(noisy):
    n = len(noisy)
    assert n == 20001
    for c, e in _residuals(noisy).items():
        assert abs(e.mean()) < 4.0 * SIGMA[c] / math.sqrt(n), c
        assert e.std() == pytest.approx(SIGMA[c], rel=0.03), c


def test_gaussian_channels_are_white_and_independent(noisy):
    E = np.array([e / SIGMA[c] for c, e in _residuals(noisy).items()])
    C = np.corrcoef(E)
    off = C[~np.eye(6, dtype=bool)]
    assert np.abs(off).max() < 0.03  # 4 standard errors of a correlation over 20,001 samples
    for e in E:
        assert abs(np.corrcoef(e[1:], e[:-1])[0, 1]) < 0.03  # white: no lag-1 correlation


def test_the_sensors_noise_is_independent_of_a_disturbance_with_the_same_seed(noisy):
    """The Gauss-Markov forces draw ``normal(seed, k, axis)``; the sensor draws from a salted
    seed: no correlation with those draws, at any of the first lags."""
    nrm = python_twin(normal)
    k = np.arange(len(noisy))
    for axis in range(3):
        with np.errstate(over="ignore"):  # the generator's arithmetic wraps, as compiled
            xi = np.array([nrm(7, int(i), axis) for i in k])
        for c, e in _residuals(noisy).items():
            for lag in range(0, 25, 6):
                rho = np.corrcoef(e[lag:] / SIGMA[c], xi[:len(xi) - lag])[0, 1]
                assert abs(rho) < 0.03, (axis, c, lag)


def test_metrics_stay_on_the_true_state_and_the_summary_gives_what_the_law_saw(noisy):
    np.testing.assert_allclose(noisy["R_e"], np.hypot(noisy["x"] - noisy["x_d"],
                                                      noisy["y"] - noisy["y_d"]), rtol=1e-12)
    s = noisy.summary
    assert s["sensor"] == "gaussian"
    assert s["rms_seen_position_error"] == pytest.approx(math.hypot(SIGMA["x"], SIGMA["y"]),
                                                           rel=0.03)
    assert s["rms_seen_heading_error"] == pytest.approx(SIGMA["psi"], rel=0.03)


def test_the_noise_is_seeded_and_the_same_on_every_path():
    s = _gaussian(_open_loop(2.0))
    a, b = usvtrack.simulate(s), usvtrack.simulate(s)
    other = usvtrack.simulate(s.set("sensor.seed", 8))
    np.testing.assert_array_equal(a["x_meas"], b["x_meas"])
    assert not np.array_equal(a["x_meas"], other["x_meas"])
    law = _gaussian(usvtrack.paper_scenario("I"))
    law = law.replace(simulation=law.simulation.replace(T=3.0))
    one = usvtrack.simulate(law).summary
    for vectorised in (False, True):
        (got,) = simulate_batch([law], workers=1, vectorised=vectorised)
        assert {k: v for k, v in got.items() if k not in ("wall_time", "case", "changed")} == {
            k: v for k, v in one.items() if k != "wall_time"}, vectorised


# ------------------------------------------------------------------------------------- GNSS
def _gnss(s, **kw):
    base = {"sensor.kind": "gnss", "sensor.rate": 10.0, "sensor.latency": 0.03,
            "sensor.sigma_pos": 0.0, "sensor.sigma_psi": 0.0, "sensor.bias_pos": 0.0,
            "sensor.bias_psi": 0.0, "sensor.sigma_u": 0.0, "sensor.sigma_v": 0.0,
            "sensor.sigma_r": 0.0, "sensor.dropout": 0.0, "sensor.seed": 3}
    base.update({f"sensor.{k}": v for k, v in kw.items()})
    return s.set_all(list(base.items()))


def test_gnss_fixes_arrive_on_their_schedule():
    """Rate 10 Hz at Ts = 1 ms: a fix every 100 samples, each delivered 30 samples after it was
    taken (the first at once) and held: x_meas(k) = x(100·m) for the last fix m delivered by k,
    exactly (no noise, no bias), and gnss_age is the fix's age."""
    r = usvtrack.simulate(_gnss(_open_loop(2.0)))
    k = np.arange(len(r))
    m = np.where(k < 30, 0, (k - 30) // 100)
    for c in ("x", "y", "psi"):
        np.testing.assert_array_equal(r[f"{c}_meas"], r[c][100 * m], err_msg=c)
    for c in ("u", "v", "r"):
        np.testing.assert_array_equal(r[f"{c}_meas"], r[c])
    np.testing.assert_allclose(r["gnss_age"], (k - 100 * m) * 1e-3, rtol=1e-12)
    assert r["gnss_lost"].sum() == 0


def test_gnss_dropouts_have_their_probability_and_hold_the_last_fix():
    r = usvtrack.simulate(_gnss(_open_loop(100.0), dropout=0.3))
    lost = r["gnss_lost"]
    fixes = np.arange(100, len(r), 100)  # the fix at t = 0 is never lost
    n = len(fixes)
    assert set(np.flatnonzero(lost)) <= set(fixes)
    p = lost[fixes].mean()
    assert abs(p - 0.3) < 4.0 * math.sqrt(0.3 * 0.7 / n), p
    x = r["x_meas"]
    for f in fixes[lost[fixes] == 1][:50]:  # the lost fix's delivery changes nothing
        if f + 30 < len(r):
            assert x[f + 30] == x[f + 29]


def test_gnss_bias_is_a_stationary_gauss_markov_process():
    """Bias σ 0.05 m, T 2 s, fixes at 10 Hz: over 2,000 fixes its deviation is σ (the process
    starts stationary) and its correlation from fix to fix is exp(−0.1/2)."""
    r = usvtrack.simulate(_gnss(_open_loop(200.0), bias_pos=0.05, bias_T=2.0))
    b = r["gnss_bias_x"][::100]
    assert b.std() == pytest.approx(0.05, rel=0.2)
    assert np.corrcoef(b[1:], b[:-1])[0, 1] == pytest.approx(math.exp(-0.05), abs=0.03)
    k = np.arange(len(r))
    m = np.where(k < 30, 0, (k - 30) // 100)
    np.testing.assert_allclose(r["x_meas"], r["x"][100 * m] + r["gnss_bias_x"][100 * m],
                               rtol=0, atol=1e-15)


def test_the_bound_judges_the_true_vessel_while_the_law_tracks_its_measurement():
    """A near-constant GNSS bias (T = 1e9 s) of ~0.2 m with b_inf = 0.05 m: the paper's law
    drives its *measured* error down, the true vessel stays off by the bias, and the run ends
    pp_violated when b1(t) falls below the true error — never judged on what the law saw."""
    s = usvtrack.paper_scenario("I", quantizer="none")
    s = _gnss(s, rate=1000.0, latency=0.0, bias_pos=0.2, bias_T=1e9, seed=11)
    r = usvtrack.simulate(s)
    bias = math.hypot(r["gnss_bias_x"][-1], r["gnss_bias_y"][-1])
    assert bias > 0.06  # larger than b_inf: the true vessel cannot keep the bound
    assert r.status == "pp_violated"
    R_e_seen = np.hypot(r["x_meas"] - r["x_d"], r["y_meas"] - r["y_d"])
    assert r["R_n"][-1] >= 0.99 and R_e_seen[-1] < r["b1"][-1]
    assert r["R_e"][-1] == pytest.approx(bias, rel=0.25)


def test_a_latency_beyond_the_fix_period_is_refused_in_one_line(tmp_path):
    cfg = tmp_path / "late.toml"
    cfg.write_text('[sensor]\nkind = "gnss"\nrate = 10.0\nlatency = 0.2\n')
    p = subprocess.run([sys.executable, "-m", "usvtrack", "run", str(cfg), "--out",
                        str(tmp_path / "o")], capture_output=True, text=True)
    assert p.returncode == 2 and not (tmp_path / "o").exists()
    assert p.stderr.count("\n") == 1 and "sensor.latency" in p.stderr and "1/rate" in p.stderr


# ------------------------------------------------------------------ grades, studies, Monte Carlo
def test_a_grade_is_physical_and_in_bis_units_for_the_paper_vessel():
    from usvtrack.models.grades import GRADES, grade_settings

    otter = dict(grade_settings("rtk", "otter"))
    assert otter["sensor.sigma_pos"] == GRADES["rtk"]["sigma_pos"] == 0.01
    paper = dict(grade_settings("rtk", "paper", seed=4))
    t = math.sqrt(76.2 / 9.81)  # the bis unit of time
    assert paper["sensor.sigma_pos"] == pytest.approx(0.01 / 76.2, rel=1e-12)
    assert paper["sensor.sigma_u"] == pytest.approx(0.01 / math.sqrt(9.81 * 76.2), rel=1e-12)
    assert paper["sensor.rate"] == pytest.approx(10.0 * t, rel=1e-12)
    assert paper["sensor.latency"] == pytest.approx(0.05 / t, rel=1e-12)
    assert paper["sensor.sigma_r"] == pytest.approx(0.002 * t, rel=1e-12)
    assert paper["sensor.sigma_psi"] == 0.002 and paper["sensor.seed"] == 4
    s = usvtrack.paper_scenario("I").set_all(list(paper.items()))  # a valid sensor
    assert s.sensor.samples(0.001) == (36, 18)


def test_a_study_draws_a_seed_per_case_from_the_cases_own_generator():
    from usvtrack.studies.study import loads_study

    text = ('[study]\nname = "s"\nbase = "paper-I"\nseed = 5\nreplicates = 6\n[set]\n'
            '"sensor.kind" = "gaussian"\n[[vary]]\nfield = "sensor.seed"\nseed = true\n'
            '[[vary]]\nfield = "disturbance.k_d"\nuniform = [0.0, 0.05]\n')
    st = loads_study(text)
    fast = st.draw_columns(np.arange(6))
    for k in range(6):
        rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(5, spawn_key=(k,))))
        want = int(rng.random() * 2.0 ** 53)
        s, values, _ = st.case(k)
        assert s.sensor.seed == values["sensor.seed"] == want == int(fast[0][k])
    with pytest.raises(usvtrack.ConfigError, match=r"vary\[0\]\.seed.*must be true"):
        loads_study(text.replace("seed = true", "seed = 1"))


def test_the_monte_carlo_takes_a_grade_and_the_kalman_filter():
    from usvtrack.studies.montecarlo import suite_studies

    st = suite_studies("default", 6, base="robust-I", sensor="rtk", estimator="kalman")
    seeds = set()
    for study in st.values():
        for k in range(study.n_cases):
            s, _, _ = study.case(k)
            assert s.component_name("sensor") == "gnss"
            assert s.component_name("estimator") == "kalman"
            assert s.estimator.latency == s.sensor.latency
            seeds.add(s.sensor.seed)
    assert len(seeds) == 6
    with pytest.raises(usvtrack.ConfigError, match="--estimator"):
        suite_studies("default", 6, sensor="ideal", estimator="kalman")
    with pytest.raises(usvtrack.ConfigError, match="--sensor"):
        suite_studies("default", 6, sensor="rtx")


def test_a_study_varies_the_sensor_and_the_estimator_like_any_component(tmp_path):
    """Options switch the slot by its dotted paths; each case runs what its label says (its
    rerun from the study file gives the stored result)."""
    from usvtrack.studies.study import loads_study
    from usvtrack.studies.sweep import open_store, run_study

    text = ('[study]\nname = "nav"\nbase = "paper-I"\nseed = 3\n[set]\n'
            '"simulation.T" = 0.5\n"quantizer.u.kind" = "none"\n"quantizer.r.kind" = "none"\n'
            '[[vary]]\nfield = "nav"\n[vary.options.ideal]\n"sensor.kind" = "ideal"\n'
            '[vary.options.gnss]\n"sensor.kind" = "gnss"\n"sensor.dropout" = 0.2\n'
            '[vary.options.gnss-kf]\n"sensor.kind" = "gnss"\n"estimator.kind" = "kalman"\n')
    study = loads_study(text)
    run_study(study, tmp_path / "o", workers=1, progress=False)
    with open_store(tmp_path / "o") as store:
        df = store.frame()
    assert list(df["nav"]) == ["ideal", "gnss", "gnss-kf"]
    for k in range(3):
        s, _, _ = study.case(k)
        r = usvtrack.simulate(s)
        assert (s.component_name("sensor"), s.component_name("estimator")) == (
            ("ideal", "none"), ("gnss", "none"), ("gnss", "kalman"))[k]
        assert r.summary["final_R_e"] == df["final_R_e"][k]
        # the store keeps what the law saw (0 behind the ideal sensor)
        for m in ("rms_seen_position_error", "rms_seen_heading_error"):
            assert r.summary[m] == df[m][k], m
        assert (df["rms_seen_position_error"][k] > 0) == (k > 0)


def test_the_monte_carlo_refuses_an_estimator_without_a_sensor_in_one_line(tmp_path):
    p = subprocess.run([sys.executable, "-m", "usvtrack", "montecarlo", "--estimator", "kalman",
                        "--cases", "2", "--out", str(tmp_path / "o")],
                       capture_output=True, text=True)
    assert p.returncode == 2 and p.stderr.count("\n") == 1 and "--estimator" in p.stderr
    assert not (tmp_path / "o").exists()


def test_the_monte_carlo_runs_only_the_families_asked_for(tmp_path):
    p = subprocess.run([sys.executable, "-m", "usvtrack", "montecarlo", "--suite", "stress",
                        "--families", "noisy", "--cases", "2", "--out", str(tmp_path / "o")],
                       capture_output=True, text=True)
    assert p.returncode == 2 and "families" in p.stderr and "noise, gnss" in p.stderr


def test_a_noisy_study_gives_the_same_bits_on_dask(tmp_path):
    """The sensor's noise depends on (seed, k) alone: a study of GNSS cases, a seed each, gives
    the same stored results on a Dask cluster as in one local process."""
    pytest.importorskip("dask.distributed")
    import pandas as pd

    from usvtrack.studies.study import loads_study
    from usvtrack.studies.sweep import open_store, run_study

    text = ('[study]\nname = "gnss-dask"\nbase = "paper-I"\nseed = 9\nreplicates = 4\n[set]\n'
            '"simulation.T" = 1.0\n"sensor.kind" = "gnss"\n"sensor.dropout" = 0.3\n'
            '"estimator.kind" = "kalman"\n[[vary]]\nfield = "sensor.seed"\nseed = true\n')
    frames = []
    for where, kw in (("local", {"workers": 1}), ("dask", {"dask": "local:2", "chunk_size": 1})):
        run_study(loads_study(text), tmp_path / where, progress=False, **kw)
        with open_store(tmp_path / where) as store:
            frames.append(store.frame().drop(columns=["wall_s"]).sort_values("idx")
                          .reset_index(drop=True))
    pd.testing.assert_frame_equal(frames[0], frames[1])
    assert frames[0]["sensor.seed"].nunique() == 4
