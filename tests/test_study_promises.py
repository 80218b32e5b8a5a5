"""Studies keep their promises: every case validated before anything is created, errors that
cross process boundaries, a store that does not depend on the base file, reports for every
field type, no orphaned workers."""

from __future__ import annotations

import importlib
import inspect
import os
import pickle
import pkgutil
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

import usvtrack
from usvtrack import ConfigError
from usvtrack.studies.study import loads_study
from usvtrack.studies.sweep import STORE, export, open_store, report, rerun_case, run_study

PLUGINS = Path(__file__).parent / "plugins"
NORMAL_KD = """[study]
base = "paper-I"
seed = 0
replicates = 20
[set]
"simulation.T" = 0.5
[[vary]]
field = "disturbance.k_d"
normal = [0.01, 0.02]
"""


def _cli(*args, **kw):
    return subprocess.run([sys.executable, "-m", "usvtrack", *map(str, args)],
                          capture_output=True, text=True, **kw)


@pytest.mark.parametrize("extra", [[], ["--dask", "local:1"]])
def test_an_invalid_draw_is_named_before_anything_is_created(tmp_path, extra):
    p = tmp_path / "s.toml"
    p.write_text(NORMAL_KD)
    r = _cli("sweep", p, "--out", tmp_path / "o", *extra)
    assert r.returncode == 2
    line = r.stderr.strip()
    assert len(line.splitlines()) == 1 and "Traceback" not in r.stderr
    assert line.startswith("usvtrack: error: c000003 vary[0] (disturbance.k_d) = -0.0107")
    assert "must be a number >= 0" in line
    assert not (tmp_path / "o").exists()
    # the same study, corrected, runs in the same --out: nothing was left behind to refuse it
    p.write_text(NORMAL_KD.replace("normal = [0.01, 0.02]", "uniform = [0.0, 0.02]"))
    assert _cli("sweep", p, "--out", tmp_path / "o", "--no-progress").returncode == 0


def test_a_polar_draw_beyond_the_bound_is_blamed_on_its_entry():
    text = ('[study]\nbase = "paper-I"\nreplicates = 5\n[[vary]]\n'
            'polar = { distance = [1.0, 40.0] }\n')
    with pytest.raises(ConfigError) as e:
        loads_study(text)
    assert e.value.path.startswith("c00000") and "vary[0] (polar)" in e.value.path
    assert "(performance.b0)" in e.value.allowed and "distance" in str(e.value)


def test_booleans_are_echoed_as_written():
    with pytest.raises(ConfigError, match=r"study.seed = true: must be an integer"):
        loads_study('[study]\nbase = "paper-I"\nseed = true\n')


def test_large_studies_are_proven_valid_from_their_supports(monkeypatch):
    text = ('[study]\nbase = "paper-I"\nreplicates = 1000000\n[[vary]]\nfield = "disturbance.k_d"\n'
            'uniform = [0.0, 0.05]\n[[vary]]\nfield = "quantizer.u.delta"\n'
            'loguniform = [0.005, 0.2]\n[[vary]]\npolar = { distance = [1.0, 25.0] }\n')
    calls = []
    orig = usvtrack.studies.study.Study.case
    monkeypatch.setattr(usvtrack.studies.study.Study, "case",
                        lambda self, k: calls.append(k) or orig(self, k))
    s = loads_study(text)
    assert s.n_cases == 1_000_000 and s.support_is_valid() and not calls
    # a support that cannot be proven (a normal draw of a bounded field): the drawn values are
    # checked without building the cases, and only an invalid draw makes it build them
    unproven = loads_study(NORMAL_KD.replace("[0.01, 0.02]", "[0.05, 0.001]"), validate=False)
    assert not unproven.support_is_valid() and unproven.draws_are_valid()
    calls.clear()
    unproven.validate(exhaustive_below=1)
    assert calls == []
    invalid = loads_study(NORMAL_KD, validate=False)
    assert not invalid.draws_are_valid()
    with pytest.raises(ConfigError, match=r"^c000003 vary\[0\]"):
        invalid.validate(exhaustive_below=1)
    assert calls == [0, 1, 2, 3]


def _project_exceptions() -> list[type]:
    found = set()
    for m in pkgutil.walk_packages(usvtrack.__path__, "usvtrack."):
        if m.name.endswith("__main__"):
            continue
        mod = importlib.import_module(m.name)
        for _, obj in inspect.getmembers(mod, inspect.isclass):
            if issubclass(obj, BaseException) and obj.__module__.startswith("usvtrack"):
                found.add(obj)
    return sorted(found, key=lambda c: c.__qualname__)


def test_every_project_exception_survives_pickling():
    excs = _project_exceptions()
    assert ConfigError in excs
    for cls in excs:
        e = cls("controller.k1", -1.0, "must be a number > 0")
        back = pickle.loads(pickle.dumps(e))
        assert back == e and type(back) is cls and str(back) == str(e)


def test_a_case_that_fails_in_a_worker_is_recorded_not_fatal(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(PLUGINS))
    monkeypatch.setenv("PYTHONPATH", str(PLUGINS))
    p = tmp_path / "s.toml"
    p.write_text('[study]\nbase = "paper-I"\nreplicates = 3\n[set]\n"simulation.T" = 0.2\n'
                 '"controller.name" = "faulty_controller:Raises"\n[[vary]]\n'
                 'field = "controller.k1"\nvalues = [0.01, 0.05]\n')
    res = run_study(p, tmp_path / "o", workers=2, chunk_size=1, progress=False)
    assert res["remaining"] == 0
    with open_store(tmp_path / "o") as store:
        df = store.frame()
    assert list(df["status"]) == ["ok"] * 3 + ["error"] * 3
    assert df["message"].iloc[-1] == "RuntimeError: refusing k1 = 0.05"


BASE = """[scenario]
name = "b"
[disturbance]
k_d = 0.02
"""


def test_the_store_keeps_its_own_base(tmp_path):
    """rerun, export and report use the stored base: editing or deleting the file changes
    nothing, and rerun reproduces the stored row to the bit."""
    (tmp_path / "base.toml").write_text(BASE)
    p = tmp_path / "s.toml"
    p.write_text('[study]\nbase = "base.toml"\nreplicates = 2\n[set]\n"simulation.T" = 1.0\n'
                 '[[vary]]\nfield = "initial.x"\nuniform = [-6.0, -4.0]\n')
    out = tmp_path / "o"
    run_study(p, out, workers=1, progress=False)
    with open_store(out) as store:
        row = store.frame().iloc[1]
    (tmp_path / "base.toml").write_text(BASE.replace("0.02", "0.03"))
    r = rerun_case(out, "c000001", tmp_path / "r1", figures=False)
    assert r.summary["max_R_n"] == row["max_R_n"] and r.summary["samples"] == row["samples"]
    assert r.summary["rms_R_e_last_50s"] == row["rms_R_e_last_50s"]
    (tmp_path / "base.toml").unlink()
    r2 = rerun_case(out, "c000001", tmp_path / "r2", figures=False)
    assert r2.summary == r.summary
    assert export(out, "csv").exists() and report(out).exists()
    again = _cli("sweep", "rerun", out, "c000001", "--out", tmp_path / "r3", "--no-figures")
    assert again.returncode == 0, again.stderr


def test_a_store_of_another_code_version_is_not_resumed(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('[study]\nbase = "paper-I"\n[set]\n"simulation.T" = 0.1\n')
    out = tmp_path / "o"
    run_study(p, out, workers=1, progress=False)
    db = sqlite3.connect(out / STORE)
    db.execute("UPDATE meta SET value = 'f00' WHERE key = 'source_hash'")
    db.commit()
    db.close()
    with pytest.raises(ConfigError, match="two code versions must not mix"):
        run_study(p, out, workers=1, progress=False)
    assert run_study(p, out, workers=1, progress=False, force_new=True)["ran"] == 1


def test_reports_handle_strings_booleans_and_log_fields(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('[study]\nbase = "paper-I"\nseed = 2\nreplicates = 8\n[set]\n'
                 '"simulation.T" = 0.3\n[[vary]]\nfield = "quantizer.u.kind"\n'
                 'choice = ["hlq", "log"]\n[[vary]]\nfield = "quantizer.r.delta"\n'
                 'loguniform = [0.005, 0.2]\n')
    out = tmp_path / "o"
    run_study(p, out, workers=1, progress=False)
    text = report(out).read_text()
    assert "### By quantizer.u.kind" in text and "| hlq |" in text
    assert (out / "report" / "scatter_max_R_n.png").exists()
    assert "worst first" in text


def test_workers_end_with_their_parent(tmp_path):
    """kill -9 of the coordinating process alone: its pool workers exit within seconds."""
    p = tmp_path / "s.toml"
    p.write_text('[study]\nbase = "paper-I"\nreplicates = 400\n[set]\n"simulation.T" = 20.0\n'
                 '[[vary]]\nfield = "initial.x"\nuniform = [-6.0, -4.0]\n')
    proc = subprocess.Popen([sys.executable, "-m", "usvtrack", "sweep", str(p), "--out",
                             str(tmp_path / "o"), "--workers", "2", "--no-progress"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    children: list[int] = []
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and len(children) < 2:
        time.sleep(0.2)
        children = _children(proc.pid)
    assert len(children) >= 2, "no workers started"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and any(_alive(c) for c in children):
        time.sleep(0.2)
    assert not any(_alive(c) for c in children)


def _children(pid: int) -> list[int]:
    out = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            out += [int(x) for x in (task / "children").read_text().split()]
        except OSError:
            pass
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0]
    except OSError:
        return False
    return state != "Z"


def test_scenario_file_given_as_study_says_so(tmp_path):
    r = _cli("sweep", Path(__file__).parent.parent / "examples" / "leakage.toml", "--out",
             tmp_path / "o")
    assert r.returncode == 2 and "is a scenario, not a study" in r.stderr
    assert not (tmp_path / "o").exists()


def test_failed_commands_leave_no_directories(tmp_path):
    for args in (["montecarlo", "--base", "V"], ["sweep", tmp_path / "missing.toml"],
                 ["sweep", "rerun", tmp_path / "nodir", "c000001"]):
        r = _cli(*args, "--out", tmp_path / "o")
        assert r.returncode == 2 and not (tmp_path / "o").exists(), args
    p = tmp_path / "s.toml"
    p.write_text('[study]\nbase = "paper-I"\n')
    for d in ("local:0", "foo"):
        r = _cli("sweep", p, "--dask", d, "--out", tmp_path / "o")
        assert r.returncode == 2 and not (tmp_path / "o").exists()



_ALL_UNIFORM = """
[study]
name = "draws"
base = "paper-I"
seed = 7
replicates = 300
[[vary]]
polar = { distance = [1, 12], bearing = [-3.14159, 3.14159], heading = [-0.6, 0.6] }
[[vary]]
field = "initial.u"
uniform = [-1, 2]
[[vary]]
field = "quantizer.u.delta"
loguniform = [0.005, 0.3]
[[vary]]
field = "controller.k1"
values = [1.0, 2.0]
"""


@pytest.mark.parametrize("area", [False, True])
def test_uniform_draws_taken_at_once_are_numpys_uniform_one_by_one(area, numpy_draws):
    """Cases whose random entries draw only uniform numbers take them in one call; each value
    is the one ``Generator.uniform`` gives, drawn entry by entry from the case's own seed. A
    study with a normal entry draws entry by entry, with the same values."""
    text = _ALL_UNIFORM.replace("heading = [-0.6, 0.6] }",
                                f"heading = [-0.6, 0.6], area = {str(area).lower()} }}")
    mixed = text.replace("uniform = [-1, 2]", "normal = [0, 1]")
    for t, at_once in ((text, 5), (mixed, None)):
        study = loads_study(t)
        assert study._uniform_draws == at_once
        for k in range(study.n_cases):
            assert study.draws(k) == numpy_draws(study, k), k
