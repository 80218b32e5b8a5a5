"""The benchmark's metrics against the record, the leaderboard against single runs, resuming,
suites, tuning."""

from __future__ import annotations

import csv
import math
import re
import subprocess
import sys

import numpy as np
import pytest

import usvtrack
from usvtrack.config import preset
from usvtrack.studies.benchmark import load_suite, run_benchmark, study_text
from usvtrack.studies.study import loads_study
from usvtrack.studies.sweep import run_study
from usvtrack.studies.tune import run_tuning, score, training_scenarios


def _short(name="paper-I", T=100.0):
    s = preset(name)
    return s.replace(simulation=s.simulation.replace(T=T, log_every=1))


# ---------------------------------------------------------------- metrics over every sample
def test_error_integrals_and_total_variation_equal_their_sums_over_the_record():
    s = _short()
    r = usvtrack.simulate(s)
    Ts, t, R_e = s.simulation.Ts, r["t"], r["R_e"]
    m = r.summary
    assert m["iae"] == pytest.approx(np.sum(R_e[:-1]) * Ts, rel=1e-12)
    assert m["itae"] == pytest.approx(np.sum(t[:-1] * R_e[:-1]) * Ts, rel=1e-12)
    # the ideal thrusters apply what was sent
    assert m["total_variation_u"] == pytest.approx(np.abs(np.diff(r["Q_tau_u"])).sum(), rel=1e-12)
    assert m["total_variation_r"] == pytest.approx(np.abs(np.diff(r["Q_tau_r"])).sum(), rel=1e-12)
    outside = np.flatnonzero(R_e >= s.performance.b_inf)
    assert 0 < outside[-1] < len(t) - 1  # it settles within the horizon
    assert m["settling_time"] == pytest.approx(t[outside[-1]] + Ts, abs=1e-12)


def test_a_run_that_ends_early_has_no_settling_time():
    r = usvtrack.simulate(preset("paper-II"), log_every=1000)
    assert r.status == "diverged" and r.summary["settling_time"] is None


# ---------------------------------------------------------------- the benchmark
@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench") / "quick"
    rows = run_benchmark("quick", out, workers=1)
    return out, rows


def _csv(path):
    with open(path, encoding="utf-8") as f:
        return list(csv.DictReader(f))


def test_the_leaderboard_equals_single_runs_of_the_same_cases(quick):
    """Each row, rebuilt by hand from the preset (not from the study), run alone."""
    out, rows = quick
    assert len(rows) == 2 * 2 * 2 and {p.name for p in out.iterdir()} >= {
        "leaderboard.csv", "leaderboard.md", "leaderboard.tex", "figures", "studies"}
    for row in rows:
        name, q = row["scenario"].split("/")
        s = preset(name).set("controller.name", row["controller"])
        if q == "none":
            s = s.set_all([("quantizer.u.kind", "none"), ("quantizer.r.kind", "none")])
        m = usvtrack.simulate(s.replace(simulation=s.simulation.replace(T=20.0))).summary
        assert row["status"] == m["status"]
        for key, mine in (("iae", "iae"), ("itae", "itae"), ("max_R_n", "max_R_n"),
                          ("rms_steady", "rms_R_e_last_50s")):
            assert row[key] == m[mine], key
        assert row["effort"] == m["effort_u"] + m["effort_r"]
        assert row["transmissions_per_s"] == (m["transmissions_per_s_u"]
                                              + m["transmissions_per_s_r"])
    on_disk = _csv(out / "leaderboard.csv")
    assert [r["controller"] for r in on_disk] == [r["controller"] for r in rows]
    assert float(on_disk[0]["iae"]) == rows[0]["iae"]  # written exactly
    assert r"\toprule" in (out / "leaderboard.tex").read_text()
    md = (out / "leaderboard.md").read_text()
    assert "## Success" in md and "## iae [m s]" in md and "| robust | 1.00 |" in md


def test_a_resumed_benchmark_equals_an_uninterrupted_one(quick, tmp_path):
    full, _ = quick
    suite = load_suite("quick")
    out = tmp_path / "resumed"
    out.mkdir()
    (out / "benchmark.toml").write_text(suite.text)  # as an interrupted benchmark leaves it
    first = suite.of_role("test")[0]
    run_study(loads_study(study_text(suite, first), suite.root), out / "studies" / first.name,
              workers=1, chunk_size=1, max_chunks=1, progress=False)
    run_benchmark(suite, out, workers=1, figures=False)
    drop = lambda rows: [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]  # noqa
    assert drop(_csv(out / "leaderboard.csv")) == drop(_csv(full / "leaderboard.csv"))


def test_a_directory_of_something_else_is_refused(tmp_path):
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "file.txt").write_text("mine")
    r = subprocess.run([sys.executable, "-m", "usvtrack", "benchmark", "quick", "--out",
                        str(tmp_path / "x")], capture_output=True, text=True)
    assert r.returncode == 2 and "holds something else" in r.stderr
    assert (tmp_path / "x" / "file.txt").read_text() == "mine"


@pytest.mark.parametrize(("text", "field"), [
    ('[suite]\nname = "x"\n[controllers.a]\n"controller.name" = "nope"\n'
     '[[scenarios]]\nname = "p"\nbase = "paper-I"\n', "controller.name"),
    ('[suite]\nname = "x"\n[controllers.a]\n"controller.name" = "paper"\n', "scenarios"),
    ('[suit]\nname = "x"\n', "suit"),
    ('[suite]\nhorizon = -1.0\n', "suite.horizon"),
    ('[suite]\nname = "x"\n[controllers.a]\n"controller.name" = "paper"\n'
     '[[scenarios]]\nname = "p"\nbase = "paper-I"\nsensor = "rtx"\n', "scenarios[0].sensor"),
    ('[suite]\nname = "x"\n[controllers.a]\n"controller.name" = "paper"\n'
     '[[scenarios]]\nname = "p"\nbase = "paper-I"\nestimator = "kalman"\n',
     "scenarios[0].estimator"),
])
def test_a_bad_suite_is_one_line_and_creates_nothing(tmp_path, text, field):
    f = tmp_path / "s.toml"
    f.write_text(text)
    out = tmp_path / "o"
    r = subprocess.run([sys.executable, "-m", "usvtrack", "benchmark", str(f), "--out",
                        str(out)], capture_output=True, text=True)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and field in lines[0], r.stderr
    assert not out.exists()


def test_the_standard_suite_covers_what_it_promises():
    suite = load_suite("standard")
    test = suite.of_role("test")
    bases = [suite.base_of(sc).set_all(list(sc.changes)) for sc in test]
    assert len(suite.controllers) >= 5 and len(test) >= 8
    assert {f"paper-{k}" for k in ("I", "II", "III", "IV")} <= {sc.base for sc in test}
    assert len({b.component_name("vessel") for b in bases} - {"paper"}) >= 2
    assert len({b.component_name("reference") for b in bases} - {"target"}) >= 3
    kinds = {str(b.component_name("disturbance")) for b in bases}
    assert any("current" in k for k in kinds) and any("gauss-markov" in k for k in kinds)
    assert set(suite.quantizers) == {"hlq", "none"}
    assert dict(suite.controllers["mpc"])["controller.name"] == "mpc"


def test_the_standard_suites_gains_are_tuned_per_vessel_on_that_vessels_training_scenarios():
    """Every tuned controller has a fragment per vessel of the held-out scenarios (the supply
    vessel takes the paper vessel's, ``default``), and each fragment's provenance says it was
    tuned for that vessel on training scenarios of that vessel only, none of them benchmarked."""
    suite = load_suite("standard")
    test = suite.of_role("test")
    train = {sc.name: suite.vessel_of(sc) for sc in suite.of_role("train")}
    assert not set(train) & {sc.name for sc in test}
    for label, by in suite.gains.items():
        assert set(by) == {"default", "cybership2", "otter"}, label
        for key, path in by.items():
            vessel = "paper" if key == "default" else key
            head = (suite.root / path).read_text().splitlines()
            assert f"--vessel {vessel} " in head[0], (label, path)
            names = head[1].removeprefix("# training scenarios: ").split(", ")
            assert names and all(train[n] == vessel for n in names), (label, path)
        for sc in test:
            assert suite.gain_set(label, suite.vessel_of(sc)) == by.get(
                suite.vessel_of(sc), by["default"])


def test_the_standard_suite_runs_each_scenario_again_through_rtk_gnss():
    """Each held-out scenario has a twin ``<name>-rtk``: the same changes, then the RTK grade in
    the units of its vessel (the paper's bis units, the real vessels' metres) and the filter."""
    from usvtrack.models.grades import grade_settings, kalman_settings

    suite = load_suite("standard")
    test = {sc.name: sc for sc in suite.of_role("test")}
    clean = [n for n in test if not n.endswith("-rtk")]
    assert len(clean) == 8 and {f"{n}-rtk" for n in clean} <= set(test)
    for n in clean:
        twin = test[f"{n}-rtk"]
        base = suite.base_of(test[n]).set_all(list(test[n].changes))
        vessel = base.component_name("vessel")
        assert twin.base == test[n].base
        assert twin.changes == test[n].changes + tuple(
            grade_settings("rtk", vessel, seed=1) + kalman_settings("rtk", vessel))
    s = suite.base_of(test["cs2-circle-rtk"]).set_all(list(test["cs2-circle-rtk"].changes))
    assert s.sensor.sigma_pos == 0.01 and s.component_name("estimator") == "kalman"


# ---------------------------------------------------------------- tuning
def test_the_score_ranks_completed_runs_before_failed_ones():
    ok = {"status": "ok", "iae": 50.0, "max_R_n": 0.5, "t_end": 100.0}
    crossed = dict(ok, max_R_n=1.2)
    failed = {"status": "diverged", "iae": 1.0, "max_R_n": 0.1, "t_end": 90.0}
    assert score(ok, 5.0, 100.0) == pytest.approx(0.1)
    assert score(crossed, 5.0, 100.0) == pytest.approx(1.1)
    assert score(failed, 5.0, 100.0) == pytest.approx(10.1)
    assert score(ok, 5.0, 100.0) < score(crossed, 5.0, 100.0) < score(failed, 5.0, 100.0)


def test_tuning_writes_the_best_candidate_and_resumes(tmp_path):
    out = tmp_path / "tune"
    r = run_tuning("paper", "quick", out, candidates=4, seed=3, workers=1)
    text = (out / "tuned.toml").read_text()
    assert "training scenarios: paper-I" in text and 'name = "paper"' in text
    law = usvtrack.CONTROLLERS.get("paper")
    assert r["improved"] == (r["score"] < r["default_score"]) == bool(r["gains"])
    assert ("defaults are kept" in text) != r["improved"]
    for k, v in r["gains"].items():
        lo, hi, _ = law.tuning[k]
        assert lo <= v <= hi
    tuned = usvtrack.loads(text)  # the file's law is the defaults with the reported gains
    assert tuned.controller == law.params_class().replace(**r["gains"])
    assert math.isfinite(r["score"]) and math.isfinite(r["default_score"])
    again = run_tuning("paper", "quick", out, candidates=4, seed=3, workers=1)
    assert again == r


def test_a_users_suite_file_with_its_own_scenario_file(tmp_path):
    """A suite of one's own: a scenario file beside it, a gains fragment, two quantizers."""
    s = preset("paper-III")
    (tmp_path / "mine.toml").write_text(usvtrack.dumps(s.replace(name="mine")))
    (tmp_path / "gains.toml").write_text('[controller]\nname = "backstepping"\nk_u = 2.0\n')
    (tmp_path / "suite.toml").write_text(
        '[suite]\nname = "own"\nhorizon = 10.0\n[controllers.bs]\ngains = "gains.toml"\n'
        '[controllers.paper]\n"controller.name" = "paper"\n[[scenarios]]\nname = "mine"\n'
        'base = "mine.toml"\n')
    rows = run_benchmark(tmp_path / "suite.toml", tmp_path / "out", workers=1, figures=False)
    assert [(r["controller"], r["scenario"]) for r in rows] == [("bs", "mine"),
                                                                ("paper", "mine")]
    alone = usvtrack.simulate(s.set_all([("controller.name", "backstepping"),
                                         ("controller.k_u", 2.0)]).replace(
        simulation=s.simulation.replace(T=10.0)))
    assert rows[0]["iae"] == alone.summary["iae"]
    assert "tuned: `gains.toml`" in (tmp_path / "out" / "leaderboard.md").read_text()


def test_each_scenario_runs_with_the_gains_of_its_vessel(tmp_path):
    """A controller with one fragment per vessel model: on the paper's vessel the default
    fragment, on CyberShip II its own — each run equals a run of the scenario with that
    fragment's gains, and the leaderboard names the fragment."""
    (tmp_path / "p.toml").write_text('[controller]\nname = "backstepping"\nk_u = 2.0\n')
    (tmp_path / "c.toml").write_text('[controller]\nname = "backstepping"\nk_u = 0.3\n'
                                     'k_psi = 0.2\n')
    (tmp_path / "suite.toml").write_text(
        '[suite]\nname = "per-vessel"\nhorizon = 5.0\n[controllers.bs.gains]\n'
        'default = "p.toml"\ncybership2 = "c.toml"\n[controllers.own]\n'
        '"controller.name" = "backstepping"\n[[scenarios]]\nname = "p3"\nbase = "paper-III"\n'
        '[[scenarios]]\nname = "cs2"\nbase = "cs2-circle"\n')
    rows = run_benchmark(tmp_path / "suite.toml", tmp_path / "out", workers=1, figures=False)
    cell = {(r["controller"], r["scenario"]): r for r in rows}
    for scen, base, gains in (("p3", "paper-III", {"k_u": 2.0}),
                              ("cs2", "cs2-circle", {"k_u": 0.3, "k_psi": 0.2})):
        s = preset(base).set("controller.name", "backstepping").set("simulation.T", 5.0)
        alone = usvtrack.simulate(s.set_all([(f"controller.{k}", v) for k, v in gains.items()]))
        assert cell["bs", scen]["iae"] == alone.summary["iae"], scen
        assert cell["own", scen]["iae"] == usvtrack.simulate(s).summary["iae"], scen
    assert cell["bs", "p3"]["gains"] == "p.toml" and cell["bs", "cs2"]["gains"] == "c.toml"
    assert cell["own", "cs2"]["gains"] == "defaults"
    md = (tmp_path / "out" / "leaderboard.md").read_text()
    assert "- `bs`: tuned: `p.toml` (default), `c.toml` (cybership2)" in md
    with open(tmp_path / "out" / "leaderboard.csv") as f:
        assert f.readline().strip().endswith(",verdict,gains")


@pytest.mark.parametrize("table, message", [
    ('cs2 = "p.toml"', "controllers.bs.gains.cs2"),
    ('default = "p.toml"\notter = "q.toml"', "must name the same law"),
    ('otter = 3', "must be a fragment's path"),
])
def test_a_gains_table_is_checked_when_the_suite_is_read(tmp_path, table, message):
    """A vessel key that is no vessel model, fragments of different laws, a key that is no
    path: refused by name before anything runs."""
    (tmp_path / "p.toml").write_text('[controller]\nname = "backstepping"\n')
    (tmp_path / "q.toml").write_text('[controller]\nname = "smc"\n')
    (tmp_path / "suite.toml").write_text(
        f'[controllers.bs.gains]\n{table}\n[[scenarios]]\nname = "p"\nbase = "paper-I"\n')
    with pytest.raises(usvtrack.ConfigError, match=re.escape(message)):
        load_suite(tmp_path / "suite.toml")


def test_tuning_for_one_vessel_uses_its_training_scenarios_only(tmp_path):
    """--vessel: the standard suite's training scenarios of that vessel, and the fragment says
    so; a vessel without training scenarios is one line, exit 2, nothing made."""
    suite = load_suite("standard")
    for vessel in ("paper", "cybership2", "otter"):
        mine = training_scenarios(suite, vessel)
        assert mine and all(suite.vessel_of(sc) == vessel for sc in mine)
        others = [sc for sc in suite.of_role("train") if sc not in mine]
        assert all(suite.vessel_of(sc) != vessel for sc in others)
    out = tmp_path / "t"
    r = subprocess.run([sys.executable, "-m", "usvtrack", "tune", "backstepping", "--suite",
                        "standard", "--vessel", "supply", "--out", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 2 and not out.exists()
    assert r.stderr.count("\n") == 1 and "--vessel" in r.stderr and "cybership2" in r.stderr
    (tmp_path / "suite.toml").write_text(
        '[suite]\nname = "two"\nhorizon = 5.0\n[controllers.bs]\n'
        '"controller.name" = "backstepping"\n[[scenarios]]\nname = "p"\nbase = "paper-I"\n'
        'role = "train"\n[[scenarios]]\nname = "c"\nbase = "cs2-circle"\nrole = "both"\n')
    res = run_tuning("backstepping", tmp_path / "suite.toml", out, candidates=2, seed=1,
                     workers=1, vessel="cybership2")
    text = (out / "tuned.toml").read_text()
    assert "--vessel cybership2" in text and "training scenarios: c\n" in text
    assert sorted(p.name for p in (out / "studies").iterdir()) == ["c"]
    assert res["vessel"] == "cybership2"


def test_figures_drawn_by_two_workers_are_those_of_one(quick, tmp_path):
    """The figures' runs are simulated and drawn on a pool: the same files, pixel for pixel,
    as in this process."""
    from PIL import Image

    out, _rows = quick
    run_benchmark("quick", tmp_path / "two", workers=2)
    one = sorted(p.name for p in (out / "figures").iterdir())
    assert one and one == sorted(p.name for p in (tmp_path / "two" / "figures").iterdir())
    for name in one:
        a, b = (np.asarray(Image.open(d / "figures" / name).convert("RGB"))
                for d in (out, tmp_path / "two"))
        assert np.array_equal(a, b), name


def test_the_benchmark_says_what_it_is_doing(tmp_path):
    """Piped, the benchmark prints a plain line per scenario and the study's progress lines on
    standard error (no silent wait); --no-progress prints none of them."""
    out = tmp_path / "b"
    r = subprocess.run([sys.executable, "-m", "usvtrack", "benchmark", "quick", "--out",
                        str(out), "--no-figures", "--workers", "1"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    n = len(load_suite("quick").of_role("test"))
    for i in range(1, n + 1):
        assert f"benchmark quick: scenario {i}/{n} " in r.stderr
    assert " cases, " in r.stderr and "\r" not in r.stderr  # plain lines when piped
    quiet = subprocess.run([sys.executable, "-m", "usvtrack", "benchmark", "quick", "--out",
                            str(tmp_path / "q"), "--no-figures", "--workers", "1",
                            "--no-progress"], capture_output=True, text=True)
    assert quiet.returncode == 0 and "scenario 1/" not in quiet.stderr
