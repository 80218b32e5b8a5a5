"""The stress suite: its study files, ``usvtrack montecarlo --suite stress`` end to end, its
tables and the errors it reports before anything is created."""

from __future__ import annotations

import csv
import math
import subprocess
import sys
from pathlib import Path

import pytest

from usvtrack import cli
from usvtrack.studies.montecarlo import (
    FAMILIES,
    STATUSES,
    compare_table,
    lost_verdicts,
    run_montecarlo,
    stress_text,
    study_text,
    wilson,
)
from usvtrack.studies.study import load_study, loads_study

ROOT = Path(__file__).resolve().parents[1]
STRESS = ROOT / "examples" / "stress"


def test_the_shipped_study_files_are_the_modules():
    assert sorted(p.stem for p in STRESS.glob("*.toml")) == sorted(FAMILIES)
    for f in FAMILIES:
        assert (STRESS / f"{f}.toml").read_text() == stress_text(f), f


def test_the_study_files_load_and_change_only_their_condition():
    """Every file loads and validates all its cases; case k of every family draws from the
    same random numbers as case k of the facing half, so only the family's condition differs."""
    facing = loads_study(study_text("facing", 400, base="robust-I"))
    shared = facing.columns
    for f in FAMILIES:
        s = load_study(STRESS / f"{f}.toml")
        assert s.n_cases == 200 and s.base.controller_name == "robust"
        assert s.columns[:len(shared)] == shared
        own = {fld for fld, _, _ in FAMILIES[f].draws}
        for k in (0, 77, 199):
            mine, theirs = s.case(k)[1], facing.case(k)[1]
            same = [c for c in shared if c not in own and not c.startswith(("polar", "initial"))]
            assert all(mine[c] == theirs[c] for c in same), (f, k)
            assert mine["polar.bearing"] == theirs["polar.bearing"]
            assert mine["initial.u"] == theirs["initial.u"]


@pytest.mark.parametrize(("family", "path", "value"), [
    ("ts-0.002", "simulation.Ts", 0.002), ("ts-0.005", "simulation.Ts", 0.005),
    ("ts-0.01", "simulation.Ts", 0.01), ("horizon-300", "simulation.T", 300.0),
    ("far", "performance.b0", 75.0)])
def test_fixed_conditions(family, path, value):
    s = load_study(STRESS / f"{family}.toml")
    table, key = path.split(".")
    assert getattr(getattr(s.base, table), key) == value


def test_drawn_conditions_span_their_ranges():
    def values(f, col):
        s = load_study(STRESS / f"{f}.toml")
        return [s.case(k)[1][col] for k in range(s.n_cases)]

    far = values("far", "polar.distance")
    assert 25.0 <= min(far) < 27.0 and 58.0 < max(far) <= 60.0
    rd = values("turning", "reference.R_d")
    assert -0.05 <= min(rd) < -0.045 and 0.045 < max(rd) <= 0.05
    assert max(values("disturbance", "disturbance.k_d")) > 0.075
    om = values("disturbance", "disturbance.omega")
    assert 0.01 <= min(om) < 0.012 and 0.4 < max(om) <= 0.5
    assert max(values("quantizer", "quantizer.u.tau_min")) > 0.15
    assert min(values("final-bound", "performance.b_inf")) < 0.006
    m11 = values("inertia", "controller.m11")
    assert 0.7 * 1.1274 <= min(m11) and max(m11) <= 1.3 * 1.1274
    s = load_study(STRESS / "supply.toml")
    assert s.base.component_name("vessel") == "supply"
    tu = values("actuator", "actuator.tau_u_max")
    assert 0.3 <= min(tu) and max(tu) <= 3.0


def test_the_stress_command_runs_end_to_end(tmp_path, monkeypatch, capsys):
    """``usvtrack montecarlo --suite stress --cases 2``: every family, its tables, its
    failures; the studies' reports (5 s each) are left out here."""
    import usvtrack.studies.sweep as sweep

    monkeypatch.setattr(sweep, "report", lambda d: None)
    out = tmp_path / "st"
    args = ["montecarlo", "--suite", "stress", "--controller", "robust", "--cases", "2",
            "--workers", "1", "--no-progress", "--out", str(out)]
    assert cli.main(args) == 0
    md = (out / "montecarlo.md").read_text()
    assert "# Stress study, 2 cases per family, base robust-I, seed 20261213" in md
    for f in FAMILIES:
        assert f"## {f} (2 cases)" in md and (out / f / "results.sqlite").is_file()
    assert "## All families" in md and "## All cases" in md
    with open(out / "tables" / "families.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["family"] for r in rows] == list(FAMILIES)
    assert all(sum(int(r[s]) for s in STATUSES) == 2 for r in rows)
    bad = sum(int(r["not_ok"]) for r in rows)
    assert len(list((out / "failures").glob("*.toml"))) == bad
    assert {r["family"]: float(r["Ts"]) for r in rows}["ts-0.01"] == 0.01
    assert (out / "tables" / "status.tex").is_file()
    table = compare_table({"robust": out})
    assert table.count("| robust |") == len(FAMILIES)
    # the gnss family's cases ask the noise family's feasibility question (the same case but
    # for the sensor): where the law kept a noise case, that run witnesses the gnss twin
    frames = {}
    for f in ("noise", "gnss"):
        with sweep.open_store(out / f) as store:
            frames[f] = store.frame()
    kept = {f: {int(k) for k, st in zip(df["idx"], df["status"], strict=True) if st == "ok"}
            for f, df in frames.items()}
    v = lost_verdicts({"robust": out}, ("noise", "gnss"))
    lost_gnss = {0, 1} - kept["gnss"]
    assert sum(v[("robust", "gnss")].values()) == len(lost_gnss)
    assert v[("robust", "gnss")]["run"] == len(lost_gnss & kept["noise"])
    before = md
    assert cli.main(args) == 0  # resumed: every store complete, the same tables
    assert (out / "montecarlo.md").read_text() == before


def test_a_subset_of_families_without_reports(tmp_path):
    totals = run_montecarlo(tmp_path / "o", suite="stress", cases=2, base="paper-I",
                            families=["ts-0.01"], workers=1, progress=False, reports=False,
                            echo=lambda s: None)
    assert sum(totals.values()) == 2
    assert [p.name for p in (tmp_path / "o").iterdir() if (p / "results.sqlite").exists()] == [
        "ts-0.01"]


@pytest.mark.parametrize(("args", "what"), [
    (["--suite", "bogus"], "--suite"), (["--suite", "stress", "--cases", "1"], "--cases"),
    (["--suite", "stress", "--base", "V"], "--base")])
def test_bad_input_is_one_line_and_creates_nothing(tmp_path, args, what):
    out = tmp_path / "o"
    r = subprocess.run([sys.executable, "-m", "usvtrack", "montecarlo", *args, "--out",
                        str(out)], capture_output=True, text=True)
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and what in r.stderr
    assert not out.exists()


def test_wilson_interval():
    lo, hi = wilson(0, 200)
    assert lo == 0.0 and math.isclose(hi, 0.01884, abs_tol=1e-4)
    lo, hi = wilson(10, 200)
    assert math.isclose(lo, 0.0274, abs_tol=1e-3) and math.isclose(hi, 0.0896, abs_tol=1e-3)


def test_the_docs_table_has_every_family_and_law():
    """docs/robust.md holds the table examples/stress/table.py writes: one row per family and
    law, every case counted once."""
    text = (ROOT / "docs" / "robust.md").read_text()
    block = text.split("<!-- stress-table:begin -->")[1].split("<!-- stress-table:end -->")[0]
    assert "--suite stress" in block and "--seed 20261213" in block
    rows = [ln.split("|")[1:-1] for ln in block.splitlines() if ln.startswith("| ")][1:]
    assert [(r[0].strip(), r[3].strip()) for r in rows] == [
        (f, law) for f in FAMILIES for law in ("paper", "robust")]
    for r in rows:
        counts = [int(x) for x in r[4:10]]
        assert counts[0] == sum(counts[1:]) == 200, r
        # the lost cases, by what is known of their bound: as many as are not ok
        lost, parts = r[-1].split(":")
        assert int(lost) == 200 - counts[1] == sum(int(x) for x in parts.split("/")), r


def test_twins_that_differ_only_in_what_the_law_sees_ask_one_feasibility_question():
    from usvtrack.studies.feasibility import verdict_key

    key = {f: verdict_key(loads_study(stress_text(f, base="robust-I")).case(3)[0])
           for f in ("noise", "gnss", "actuator")}
    assert key["noise"] == key["gnss"] != key["actuator"]
    paper = verdict_key(loads_study(stress_text("actuator", base="paper-I")).case(3)[0])
    assert paper == key["actuator"]  # the law is not part of the question
