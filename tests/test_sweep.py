"""Studies: validation, stable cases, the SQLite store, resume after kill -9, Dask, exports."""

from __future__ import annotations

import io
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import usvtrack
from usvtrack import ConfigError
from usvtrack.studies.study import loads_study
from usvtrack.studies.sweep import export, open_store, report, run_study

PLUGINS = Path(__file__).parent / "plugins"

STUDY = """
[study]
name = "t"
base = "paper-I"
seed = 11
replicates = {reps}

[set]
"simulation.T" = {T}

[[vary]]
field = "disturbance.k_d"
values = [0.0, 0.04]

[[vary]]
field = "quantizer.u.delta"
loguniform = [0.005, 0.2]

[[vary]]
field = "controller.k1"
choice = [0.01, 0.05]

[[vary]]
polar = {{ distance = [1.0, 12.0], bearing = [-3.14159, 3.14159], heading = [-0.6, 0.6] }}
"""


def write_study(tmp_path, reps=5, T=2.0, name="s.toml"):
    p = tmp_path / name
    p.write_text(STUDY.format(reps=reps, T=T))
    return p


def table(out):
    store = open_store(out)
    try:
        return store.frame().drop(columns=["wall_s"])
    finally:
        store.close()


def test_cases_are_stable_and_independent(tmp_path):
    s1 = loads_study(STUDY.format(reps=5, T=2.0))
    s2 = loads_study(STUDY.format(reps=5, T=2.0))
    assert s1.n_cases == 10 and s1.digest == s2.digest
    for k in (0, 3, 9):
        c1, v1, seed1 = s1.case(k)
        c2, v2, seed2 = s2.case(k)
        assert c1 == c2 and v1 == v2 and seed1 == seed2 == f"11/{k}"
    # grid value is row-major with replicates fastest
    assert s1.case(4)[1]["disturbance.k_d"] == 0.0 and s1.case(5)[1]["disturbance.k_d"] == 0.04
    # the polar draw puts the vessel at the drawn distance, heading within the drawn offset
    cfg, v, _ = s1.case(7)
    d = np.hypot(cfg.target.x_d0 - cfg.initial.x, cfg.target.y_d0 - cfg.initial.y)
    assert d == pytest.approx(v["polar.distance"]) and 1.0 <= d <= 12.0
    assert s1.case_id(7) == "c000007" and s1.case_index("c000007") == 7


BAD = [
    ('[study]\nbase = "paper-I"\nfoo = 1\n', "study.foo"),
    ('[study]\nname = "x"\n', "study.base"),
    ('[study]\nbase = "paper-IX"\n', "study.base"),
    ('[study]\nbase = "paper-I"\nseed = -1\n', "study.seed"),
    ('[study]\nbase = "paper-I"\n[[vary]]\nfield = "disturbance.kd"\nvalues = [1]\n', "vary[0]"),
    ('[study]\nbase = "paper-I"\n[[vary]]\nfield = "simulation.T"\nvalues = [1.0]\n',
     "vary[0].field"),
    ('[study]\nbase = "paper-I"\n[[vary]]\nfield = "initial.x"\nlinspace = [0, 1]\n',
     "vary[0].linspace"),
    ('[study]\nbase = "paper-I"\n[[vary]]\nfield = "quantizer.u.delta"\nloguniform = [0, 1]\n',
     "vary[0].loguniform"),
    ('[study]\nbase = "paper-I"\n[[vary]]\nfield = "quantizer.u.delta"\nvalues = [1.5]\n',
     "vary[0]"),
    ('[study]\nbase = "paper-I"\n[[vary]]\nfield = "initial.x"\nuniform = [0, 1]\n'
     'normal = [0, 1]\n', "vary[0]"),
    ('[study]\nbase = "paper-I"\n[set]\n"vessel.m11" = -1.0\n', "set.vessel.m11"),
    ('[study]\nbase = "paper-I"\n[extra]\n', "extra"),
]


@pytest.mark.parametrize("text, field", BAD)
def test_bad_study_names_the_field(text, field):
    with pytest.raises(ConfigError) as err:
        loads_study(text)
    assert str(err.value).startswith(field), str(err.value)
    assert "\n" not in str(err.value)


def test_run_store_and_rerun(tmp_path):
    p = write_study(tmp_path)
    out = tmp_path / "out"
    res = run_study(p, out, workers=1, progress=False)
    assert res == {"cases": 10, "finished": 10, "ran": 10, "remaining": 0}
    df = table(out)
    assert list(df["case_id"]) == [f"c{k:06d}" for k in range(10)]
    assert {"disturbance.k_d", "quantizer.u.delta", "controller.k1", "initial.x",
            "polar.distance", "max_R_n", "status", "seed"} <= set(df.columns)
    # each stored row is what a run of that case alone gives
    study = open_store(out).study
    for k in (2, 7):
        s = usvtrack.simulate(study.case(k)[0]).summary
        row = df.iloc[k]
        for m in ("status", "t_end", "samples", "max_R_n", "transmissions_u"):
            assert row[m] == s[m], m
    d2 = tmp_path / "rerun"
    r = subprocess.run([sys.executable, "-m", "usvtrack", "sweep", "rerun", str(out), "c000007",
                        "--out", str(d2), "--no-figures"], capture_output=True, text=True)
    assert r.returncode in (0, 1), r.stderr
    assert (d2 / "timeseries.parquet").exists()
    assert usvtrack.load_config(d2 / "config.toml") == study.case(7)[0]


def test_resume_gives_the_uninterrupted_result(tmp_path):
    p = write_study(tmp_path, reps=8)
    full = tmp_path / "full"
    run_study(p, full, workers=1, progress=False)
    part = tmp_path / "part"
    r1 = run_study(p, part, workers=1, chunk_size=3, max_chunks=2, progress=False)
    assert r1["finished"] == 6 and r1["remaining"] == 10
    r2 = run_study(p, part, workers=2, chunk_size=5, progress=False)
    assert r2["ran"] == 10 and r2["remaining"] == 0
    pd.testing.assert_frame_equal(table(part), table(full))


def _rows(out):
    """Finished cases in the store (``None`` while it cannot be read)."""
    try:
        db = sqlite3.connect(out / "results.sqlite", timeout=1)
        try:
            return db.execute("SELECT COUNT(*) FROM cases").fetchone()[0]
        finally:
            db.close()
    except sqlite3.Error:
        return None


def test_killed_study_resumes_exactly(tmp_path):
    """kill -9 the whole process group at several moments; the resumed store equals an
    uninterrupted run: same ids, same numbers, no duplicates."""
    n = 240
    p = write_study(tmp_path, reps=n // 2, T=40.0)  # 240 cases of 40,000 steps: ~3 s of work
    ref = tmp_path / "ref"
    run_study(p, ref, workers=2, progress=False)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "usvtrack", "sweep", str(p), "--out", str(out), "--workers",
           "2", "--chunk-size", "2", "--no-progress"]
    rng = np.random.default_rng(3)
    kills, log = 0, []
    for _ in range(8):
        before = _rows(out) or 0
        proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL,
                                stderr=subprocess.PIPE)
        deadline = time.monotonic() + 120
        while proc.poll() is None and time.monotonic() < deadline:
            rows = _rows(out)
            if rows is not None and rows > before:
                break
            time.sleep(0.005)
        time.sleep(float(rng.uniform(0.0, 0.15)))
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            kills += 1
        proc.wait()
        log.append((proc.returncode, before, _rows(out), proc.stderr.read()[-300:]))
        if kills >= 3 or _rows(out) == n:
            break
    assert kills >= 1, log
    done = subprocess.run(cmd, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    got = table(out)
    assert len(got) == n and got["case_id"].is_unique
    pd.testing.assert_frame_equal(got, table(ref))


def test_changed_study_is_refused(tmp_path):
    p = write_study(tmp_path)
    out = tmp_path / "out"
    run_study(p, out, workers=1, progress=False)
    p.write_text(p.read_text().replace("seed = 11", "seed = 12"))
    r = subprocess.run([sys.executable, "-m", "usvtrack", "sweep", str(p), "--out", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "--force-new" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    res = run_study(p, out, workers=1, progress=False, force_new=True)
    assert res["ran"] == 10
    assert table(out)["seed"].iloc[0] == "12/0"


def test_dask_local_cluster_matches_local(tmp_path):
    pytest.importorskip("dask.distributed")
    p = write_study(tmp_path, reps=6)
    local = tmp_path / "local"
    run_study(p, local, workers=1, progress=False)
    dk = tmp_path / "dask"
    res = run_study(p, dk, dask="local:2", chunk_size=2, progress=False)
    assert res["remaining"] == 0
    pd.testing.assert_frame_equal(table(dk), table(local))


def test_export_report_progress_and_timeseries(tmp_path):
    p = write_study(tmp_path, reps=3)
    out = tmp_path / "out"
    buf = io.StringIO()
    run_study(p, out, workers=1, chunk_size=2, keep_timeseries=True, stream=buf)
    lines = buf.getvalue().strip().splitlines()
    assert lines and lines[-1].startswith("6/6 cases") and "\r" not in buf.getvalue()
    assert len(list((out / "timeseries").glob("c*.npz"))) == 6
    data = np.load(out / "timeseries" / "c000001.npz")
    assert data["R_e"].size == 2001
    pq = export(out, "parquet")
    cs = export(out, "csv")
    a, b = pd.read_parquet(pq), pd.read_csv(cs)
    assert len(a) == len(b) == 6 and list(a["case_id"]) == list(b["case_id"])
    rep = report(out).read_text()
    assert "## Outcome by status" in rep and "usvtrack sweep rerun" in rep
    assert (out / "report" / "dist_max_R_n.png").exists()


@pytest.mark.parametrize("backend", ["local", "dask"])
def test_worker_dying_mid_chunk_is_retried(tmp_path, monkeypatch, backend):
    if backend == "dask":
        pytest.importorskip("dask.distributed")
    # the fault is a test plug-in controller (tests/plugins/faulty_controller.py)
    monkeypatch.syspath_prepend(str(PLUGINS))
    monkeypatch.setenv("PYTHONPATH", str(PLUGINS))
    p = tmp_path / "s.toml"
    p.write_text(STUDY.format(reps=4, T=2.0).replace(
        "[set]", '[set]\n"controller.name" = "faulty_controller:DieOnce"'))
    ref = tmp_path / "ref"
    run_study(p, ref, workers=1, progress=False)
    marker = tmp_path / "died"
    monkeypatch.setenv("USVTRACK_TEST_DIE_ONCE", str(marker))
    out = tmp_path / "out"
    kw = {"dask": "local:2"} if backend == "dask" else {"workers": 2}
    res = run_study(p, out, chunk_size=2, progress=False, **kw)
    assert marker.exists()  # a worker really died
    assert res["remaining"] == 0
    pd.testing.assert_frame_equal(table(out), table(ref))


@pytest.mark.parametrize("text, args, field", [
    ('[study]\nbase = "paper-I"\n[[vary]]\nfield = "initial.q"\nvalues = [1.0]\n', [],
     "vary[0]"),
    ('[study]\nbase = "paper-I"\n', ["--dask", "udp://x"], "--dask"),
    ('[study]\nbase = "paper-I"\n', ["--dask", "local:0"], "--dask"),
])
def test_sweep_cli_bad_input_exit_2(tmp_path, text, args, field):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    r = subprocess.run([sys.executable, "-m", "usvtrack", "sweep", str(p), "--out",
                        str(tmp_path / "o"), *args], capture_output=True, text=True)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and field in lines[0] and "Traceback" not in r.stderr


def test_sweep_subcommands_on_missing_dir(tmp_path):
    for verb in ("report", "export"):
        r = subprocess.run([sys.executable, "-m", "usvtrack", "sweep", verb, str(tmp_path)],
                           capture_output=True, text=True)
        assert r.returncode == 2 and "holds no study" in r.stderr
    r = subprocess.run([sys.executable, "-m", "usvtrack", "sweep", "rerun", str(tmp_path),
                        "c000001", "--out", str(tmp_path / "x")], capture_output=True, text=True)
    assert r.returncode == 2


def test_bad_dask_address_creates_nothing(tmp_path):
    p = write_study(tmp_path)
    with pytest.raises(ConfigError, match="--dask"):
        run_study(p, tmp_path / "o", dask="local:x", progress=False)
    assert not (tmp_path / "o").exists()


def test_montecarlo_examples_match_the_shipped_study():
    from pathlib import Path

    from usvtrack.studies.montecarlo import HALVES, study_text

    ex = Path(__file__).resolve().parents[1] / "examples"
    for half in HALVES:
        assert (ex / f"montecarlo-{half}.toml").read_text() == study_text(half)
    facing = loads_study(study_text("facing"))
    anyh = loads_study(study_text("any-heading"))
    assert facing.n_cases + anyh.n_cases == 1000
    for k in range(0, 500, 37):  # the drawn ranges are the robustness study's
        for s, dmax, hmax in ((facing, 25.0, np.pi / 3), (anyh, 10.0, np.pi)):
            cfg, v, _ = s.case(k)
            assert v["polar.distance"] <= dmax and abs(v["polar.heading"]) <= hmax
            assert abs(cfg.initial.u) <= 0.5 and abs(cfg.initial.r) <= 0.2
            assert 0.0 <= cfg.disturbance.k_d <= 0.05
            assert 0.005 <= cfg.quantizer_r.delta <= 0.2
            assert 0.001 <= cfg.quantizer_u.tau_min <= 0.02


def test_montecarlo_command(tmp_path):
    out = tmp_path / "mc"
    r = subprocess.run([sys.executable, "-m", "usvtrack", "montecarlo", "--cases", "6",
                        "--seed", "5", "--out", str(out), "--no-progress"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    md = (out / "montecarlo.md").read_text()
    assert "## facing (3 cases)" in md and "## any-heading (3 cases)" in md
    n_fail = sum(1 for _ in (out / "failures").glob("*.toml"))
    fails = sum(1 for half in ("facing", "any-heading")
                for s in table(out / half)["status"] if s != "ok")
    assert n_fail == fails
    for f in (out / "failures").glob("*.toml"):
        assert usvtrack.simulate(usvtrack.load_config(f)).status != "ok"
    bad = subprocess.run([sys.executable, "-m", "usvtrack", "montecarlo", "--controller",
                          "pid9", "--out", str(tmp_path / "x")], capture_output=True,
                         text=True)
    assert bad.returncode == 2 and "--controller" in bad.stderr


def test_store_killed_before_its_schema_resumes(tmp_path):
    """A run killed right after creating results.sqlite, before any table existed."""
    p = write_study(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    sqlite3.connect(out / "results.sqlite").close()  # an empty database file
    with pytest.raises(ConfigError, match="holds no study"):
        open_store(out)
    res = run_study(p, out, workers=1, progress=False)
    assert res["remaining"] == 0 and len(table(out)) == 10


def test_a_task_holds_a_tenth_of_a_second_of_samples_or_64_cases():
    """Short cases go in tasks of 2**19 samples (2**19 // 501 = 1046 cases of 0.5 s at
    Ts = 0.001), long ones 64 to a task; never fewer than 4 tasks per worker when the cases
    allow, and never an empty task."""
    from usvtrack.studies.sweep import CHUNK_SAMPLES, chunk_cases

    assert CHUNK_SAMPLES == 2**19
    assert chunk_cases(100_000, 2, 500) == 1046
    assert chunk_cases(100_000, 2, 20_000) == 64
    assert chunk_cases(100, 2, 500) == 12  # 8 tasks of 12 and one of 4
    assert chunk_cases(3, 2, 500) == 1
    assert chunk_cases(0, 2, 500) == 1


@pytest.mark.parametrize("arrays", [True, False])
def test_the_progress_counts_the_cases_not_ok_as_the_store_holds_them(tmp_path, arrays):
    """Cases that start up to 9.9 m away with b0 = 10 m partly fail: the progress line's
    "not ok" is the number of stored rows whose status is not ok, through the arrays and case
    by case."""
    text = ('[study]\nname = "p"\nbase = "paper-I"\nseed = 3\nreplicates = 24\n[set]\n'
            '"simulation.T" = 0.8\n"performance.b0" = 10.0\n[[vary]]\n'
            'polar = { distance = [0.5, 9.9], bearing = [-3.14, 3.14], heading = [-1.0, 1.0] }\n')
    stream = io.StringIO()
    run_study(loads_study(text), tmp_path / "o", workers=1, chunk_size=5, stream=stream,
              arrays=arrays)
    with open_store(tmp_path / "o") as store:
        bad = store.db.execute("SELECT count(*) FROM cases WHERE status != 'ok'").fetchone()[0]
    assert 0 < bad < 24
    assert stream.getvalue().strip().splitlines()[-1].endswith(f"not ok {bad}")
