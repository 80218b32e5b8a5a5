"""Fault injection: every failure path ends clean — one line, the right exit status, nothing
half-written, nothing created for bad input (issue: every failure path clean)."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

import usvtrack
from usvtrack.studies.sweep import STORE, open_store, run_study

STUDY = """[study]
base = "paper-I"
replicates = {n}
[set]
"simulation.T" = {T}
[[vary]]
field = "initial.x"
uniform = [-6.0, -4.0]
"""


def _cli(*args, **kw):
    return subprocess.run([sys.executable, "-m", "usvtrack", *map(str, args)],
                          capture_output=True, text=True, **kw)


def _one_line(r, code):
    assert r.returncode == code, (r.returncode, r.stderr)
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr, r.stderr
    return r.stderr.strip()


def _no_partials(parent: Path):
    assert not [p for p in parent.iterdir() if ".partial-" in p.name or ".old-" in p.name]


# ---------------------------------------------------------------- atomic outputs, --out
def test_an_output_name_taken_by_a_directory_is_refused_then_replaced(tmp_path):
    out = tmp_path / "run"
    (out / "summary.json").mkdir(parents=True)
    (out / "fig9_stale.png").write_text("old")
    line = _one_line(_cli("run", "paper-I", "--out", out, "--no-figures"), 2)
    assert "not empty" in line and "--overwrite" in line
    r = _cli("run", "paper-I", "--out", out, "--overwrite", "--log-every", "100")
    assert r.returncode == 0, r.stderr
    assert (out / "summary.json").is_file() and not (out / "fig9_stale.png").exists()
    assert (out / "fig8_forces.png").exists()  # the new figures, not mixed with old ones
    _no_partials(tmp_path)


@pytest.mark.parametrize("out", ["", "   "])
def test_an_empty_out_is_refused(tmp_path, out):
    line = _one_line(_cli("run", "paper-I", "--out", out, cwd=tmp_path), 2)
    assert "--out" in line and not list(tmp_path.iterdir())


def test_an_export_target_under_a_file_is_one_line(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text(STUDY.format(n=2, T=0.1))
    run_study(p, tmp_path / "o", workers=1, progress=False)
    (tmp_path / "f").write_text("")
    line = _one_line(_cli("sweep", "export", tmp_path / "o", "--to", tmp_path / "f" / "x.csv"),
                     2)
    assert "--to" in line
    _no_partials(tmp_path / "o")


def test_the_record_is_parquet_by_default_csv_on_request(tmp_path):
    s = usvtrack.paper_scenario("I")
    r = usvtrack.simulate(s.replace(simulation=s.simulation.replace(T=2.0)))
    a = r.save(tmp_path / "a")
    b = r.save(tmp_path / "b", format="csv")
    pq, csv = pd.read_parquet(a / "timeseries.parquet"), pd.read_csv(b / "timeseries.csv")
    assert list(pq.columns) == list(r.names) and (pq.values == r._data).all()
    assert (csv.values == r._data).all()  # exact round trip in both
    assert (a / "timeseries.parquet").stat().st_size < 0.6 * (b / "timeseries.csv").stat().st_size
    with pytest.raises(usvtrack.ConfigError, match="not empty"):
        r.save(tmp_path / "a")


# ---------------------------------------------------------------- signals
#: run the command as a terminal's foreground job would: Ctrl-C raising KeyboardInterrupt. (A
#: shell's background job starts with SIGINT ignored, and Python then leaves it ignored.)
FOREGROUND = ("import signal, runpy; signal.signal(signal.SIGINT, signal.default_int_handler); "
              "runpy.run_module('usvtrack', run_name='__main__')")


def _start(args, tmp_path, **kw):
    return subprocess.Popen([sys.executable, "-c", FOREGROUND, *map(str, args)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


@pytest.mark.parametrize("delay", [0.6, 1.2, 1.8, 2.4])
def test_ctrl_c_during_a_run_leaves_nothing_half_written(tmp_path, delay):
    out = tmp_path / "run"
    proc = _start(["run", "paper-II", "--out", out], tmp_path)
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    if proc.returncode == 130:
        assert err.strip().splitlines() == ["usvtrack: interrupted (SIGINT); nothing was written"]
        assert not out.exists()
    else:  # it finished first: then it is whole
        assert proc.returncode == 1 and (out / "summary.json").exists()
        assert (out / "fig8_forces.png").exists() and (out / "timeseries.parquet").exists()
    _no_partials(tmp_path)


def test_an_interrupt_inside_a_destructor_adds_no_message(capsys):
    """A Ctrl-C delivered while a library's ``__del__`` runs (seen once in a cold suite:
    "Exception ignored in: ... Forward.__del__" before the interrupt line) is silenced; any
    other error in a destructor still prints."""
    from usvtrack.cli import _quiet_interrupt

    class Dies:
        def __init__(self, exc):
            self.exc = exc

        def __del__(self):
            raise self.exc

    before = sys.unraisablehook
    sys.unraisablehook = _quiet_interrupt
    try:
        d = Dies(KeyboardInterrupt())
        del d  # CPython runs __del__ now; what it raises goes to the hook
        assert capsys.readouterr().err == ""
        d = Dies(ValueError("a real bug"))
        del d
        err = capsys.readouterr().err
    finally:
        sys.unraisablehook = before
    assert "Exception ignored in" in err and "ValueError: a real bug" in err


def _finished_some(out) -> bool:
    """Whether the study's store exists and holds a finished case (read while it is written)."""
    if not (out / STORE).exists():
        return False
    try:
        with open_store(out) as store:
            return len(store.finished()) > 0
    except Exception:  # the store being created: not yet
        return False


@pytest.mark.parametrize("sig, code, word", [(signal.SIGINT, 130, "interrupted"),
                                             (signal.SIGTERM, 143, "terminated")])
def test_a_signal_ends_a_sweep_with_one_line_and_a_resumable_store(tmp_path, sig, code, word):
    p = tmp_path / "s.toml"
    p.write_text(STUDY.format(n=3000, T=20.0))
    out = tmp_path / "o"
    proc = _start(["sweep", p, "--out", out, "--workers", "2", "--chunk-size", "4",
                   "--no-progress"], tmp_path)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not _finished_some(out):  # chunks stored, not a nap
        time.sleep(0.1)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    if proc.returncode != code:  # say what the store holds: how far the study got, and how
        with open_store(out) as store:
            df = store.frame()
        err += (f"\nstore: {df['status'].value_counts().to_dict()}, "
                f"{df['message'].iloc[:2].tolist()}")
    assert proc.returncode == code, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"usvtrack: {word}") and "resume" in lines[0]
    with open_store(out) as store:
        done = len(store.finished())
    assert 0 < done < 3000
    res = run_study(p, out, workers=2, progress=False, chunk_size=4, max_chunks=2)
    assert res["ran"] == 8 and res["finished"] == done + 8  # resumes where it stopped


# ---------------------------------------------------------------- Dask
def test_an_unreachable_scheduler_is_one_line_within_the_timeout(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text(STUDY.format(n=2, T=0.1))
    t0 = time.monotonic()
    line = _one_line(_cli("sweep", p, "--out", tmp_path / "o", "--dask", "tcp://127.0.0.1:1",
                          "--dask-timeout", "2"), 2)
    assert time.monotonic() - t0 < 30 and "within 2 s" in line
    assert not (tmp_path / "o").exists()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_scheduler_that_dies_mid_study_is_one_line_and_the_rows_stay(tmp_path):
    """A real scheduler and worker on loopback; the scheduler is killed mid-study."""
    port = _free_port()
    dask = Path(sys.executable).with_name("dask")
    sched = subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                              "--no-dashboard"], stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
    worker = None
    try:
        time.sleep(3)
        worker = subprocess.Popen([dask, "worker", f"tcp://127.0.0.1:{port}", "--nthreads", "1",
                                   "--no-dashboard"], stdout=subprocess.DEVNULL,
                                  stderr=subprocess.DEVNULL)
        p = tmp_path / "s.toml"
        p.write_text(STUDY.format(n=2000, T=20.0))
        out = tmp_path / "o"
        proc = _start(["sweep", p, "--out", out, "--dask", f"tcp://127.0.0.1:{port}",
                       "--dask-timeout", "5", "--chunk-size", "4", "--no-progress"], tmp_path)
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            time.sleep(0.3)
            try:
                with open_store(out) as store:
                    if store.finished():
                        break
            except usvtrack.ConfigError:  # not yet created, or its schema not yet committed
                continue
        sched.kill()
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == 2, err
        lines = err.strip().splitlines()
        assert len(lines) == 1 and "scheduler went away" in lines[0], err
        with open_store(out) as store:
            rows = store.frame()
        assert len(rows) > 0 and rows["case_id"].is_unique
    finally:
        sched.kill()
        if worker is not None:
            worker.kill()


# ---------------------------------------------------------------- limits and names
def test_limits_are_documented_as_enforced(tmp_path):
    template = _cli("config", "paper-I").stdout
    t_line = next(line for line in template.splitlines() if line.startswith("T = "))
    assert "5e+07 samples" in t_line and "1e+06" not in t_line
    p = tmp_path / "t.toml"
    p.write_text("[simulation]\nT = 1000000.0\n")
    line = _one_line(_cli("run", p, "--out", tmp_path / "o"), 2)
    assert "simulation.T" in line and "5e+07 samples" in line
    p.write_text("[simulation]\nT = 50000.0\n")  # valid, but its record would not fit
    line = _one_line(_cli("run", p, "--out", tmp_path / "o"), 2)
    assert "--log-every" in line
    assert not (tmp_path / "o").exists()


def test_an_invalid_toml_file_is_named_by_its_path(tmp_path):
    p = tmp_path / "broken.toml"
    p.write_text("[vessel\nm11 = 1\n")
    line = _one_line(_cli("run", p, "--out", tmp_path / "o"), 2)
    assert str(p) in line and "not valid TOML" in line


def test_an_edited_preset_is_not_named_after_it(tmp_path):
    s = usvtrack.paper_scenario("II")
    e = s.replace(disturbance=s.disturbance.replace(k_d=0.02))
    assert e.name == "paper-II-modified" and "disturbance.k_d" in e.description
    assert s.replace(name="mine", disturbance=e.disturbance).name == "mine"
    text = _cli("config", "paper-II").stdout.replace("k_d = 0.04", "k_d = 0.02")
    (tmp_path / "e.toml").write_text(text)
    assert usvtrack.load_config(tmp_path / "e.toml").name == "paper-II-modified"
    assert usvtrack.loads(_cli("config", "paper-II").stdout).name == "paper-II"


def test_help_shows_every_option_with_its_default():
    for sub in ("run", "paper", "compare", "montecarlo", "sweep", "config"):
        h = _cli(sub, "--help").stdout
        assert "(default:" in h, sub
    assert "robust" in _cli("compare", "--help").stdout
    sw = _cli("sweep", "--help").stdout
    assert all(v in sw for v in ("rerun", "export", "report"))
    cfg = " ".join(_cli("config", "--help").stdout.split())
    assert all(p in cfg for p in usvtrack.config.PRESETS)
    for verb in ("rerun", "export", "report"):
        assert _cli("sweep", verb, "--help").returncode == 0


def test_study_rows_hold_every_summary_metric(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text(STUDY.format(n=2, T=0.5))
    run_study(p, tmp_path / "o", workers=1, progress=False)
    with open_store(tmp_path / "o") as store:
        df = store.frame()
    for m in ("effort_u", "effort_r", "saturated_s_u", "saturated_s_r", "warnings"):
        assert m in df.columns
    s = usvtrack.simulate(open_store(tmp_path / "o").study.case(1)[0]).summary
    assert df["effort_u"].iloc[1] == s["effort_u"]
    assert json.loads(df["warnings"].iloc[1]) == s["warnings"]
    assert os.path.exists(tmp_path / "o" / STORE)
