"""Labels that say what was measured (issue "a newcomer's first hour", item 4): the RMS window
that exists, a law that ends ``ok`` outside the bound, a horizon rounded to whole samples,
manoeuvre numbers with their units (SI, or the bis units of the paper's vessel)."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import usvtrack
from usvtrack.sim.metrics import rms_label, shown_status


def _numbers(stdout: str) -> dict[str, str]:
    return dict(line.split(None, 1) for line in stdout.splitlines())


def _cli(*args, **kw):
    return subprocess.run([sys.executable, "-m", "usvtrack", *map(str, args)],
                          capture_output=True, text=True, **kw)


def _file(tmp_path, text: str, name: str = "s.toml"):
    f = tmp_path / name
    f.write_text(text)
    return f


def test_a_short_run_says_its_rms_is_over_the_whole_run(tmp_path):
    f = _file(tmp_path, "[simulation]\nT = 15.0\n")
    p = _cli("run", f, "--out", tmp_path / "o", "--no-figures")
    assert p.returncode == 0, p.stderr
    assert "RMS R_e (whole 15 s run)" in p.stdout and "last 50 s" not in p.stdout
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["rms_window_s"] == 15.0 and rms_label(s) == "whole 15 s run"
    long = usvtrack.simulate(usvtrack.paper_scenario("I").set("simulation.T", 60.0)).summary
    assert long["rms_window_s"] == 50.0 and rms_label(long) == "last 50 s"


def test_a_law_that_leaves_the_bound_unstopped_says_so(tmp_path):
    """Open loop does not enforce the bound: it runs to its horizon, ``ok``, far outside it;
    the status line, the summary and the label say the bound was not kept."""
    f = _file(tmp_path, '[controller]\nname = "open-loop"\ntau_u = 0.0\ntau_r = 0.0\n'
                        '[simulation]\nT = 20.0\n')
    p = _cli("run", f, "--out", tmp_path / "o", "--no-figures")
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["status"] == "ok" and s["max_R_n"] > 1.0 and s["bound_kept"] is False
    assert p.stdout.startswith(f"{s['scenario']}: ok, bound not kept (max R_n = ")
    kept = usvtrack.simulate(usvtrack.paper_scenario("I").set("simulation.T", 2.0)).summary
    assert kept["bound_kept"] is True and shown_status(kept) == "ok"


def test_compare_marks_the_unbounded_variant_that_left_the_bound(tmp_path):
    from usvtrack.studies.compare import compare

    base = usvtrack.paper_scenario("I").set_all([("simulation.T", 20.0),
                                                 ("performance.b_inf", 0.001),
                                                 ("performance.l", 2.0)])
    lines: list[str] = []
    res = compare(base, tmp_path / "c", names=("paper", "no-ppc"), figures=False,
                  echo=lines.append)
    for line, (name, r) in zip(lines, res.items(), strict=True):
        kept = r.summary["max_R_n"] < 1.0
        assert ("bound not kept" in line) == (r.status == "ok" and not kept), (name, line)
    assert any(line.startswith("no-ppc") and "bound not kept" in line for line in lines)
    text = (tmp_path / "c" / "compare.md").read_text()
    assert "bound_kept" in text and "whole 20 s run" in text


def test_a_horizon_rounded_to_whole_samples_says_so(tmp_path):
    f = _file(tmp_path, "[simulation]\nT = 0.0105\n")
    p = _cli("run", f, "--out", tmp_path / "o", "--no-figures")
    assert p.returncode == 0, p.stderr
    assert "warning: simulation.T = 0.0105 s is not a whole number of samples" in p.stdout
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["t_end"] == 0.01 and s["samples"] == 11  # k = 0 … 10
    exact = usvtrack.simulate(usvtrack.paper_scenario("I").set("simulation.T", 0.01)).summary
    assert not exact["warnings"]


def test_manoeuvre_numbers_carry_their_units(tmp_path):
    p = _cli("manoeuvre", "otter", "zigzag", "--out", tmp_path / "z", "--no-figures",
             "--T", "60")
    assert p.returncode == 0, p.stderr
    lines = _numbers(p.stdout)
    assert lines["overshoot_1"].endswith(" deg") and lines["speed"].endswith(" m/s")
    assert lines["tau_r"].endswith(" N m") and lines["time_to_first_flip"].endswith(" s")
    data = json.loads((tmp_path / "z" / "manoeuvre.json").read_text())
    assert data["units"]["overshoot_1"] == "deg"
    assert "| overshoot_1 |" in (tmp_path / "z" / "manoeuvre.md").read_text()
    p = _cli("manoeuvre", "paper", "turning-circle", "--out", tmp_path / "t", "--no-figures")
    lines = _numbers(p.stdout)
    # the paper's vessel: lengths as the paper writes them, its forces non-dimensional
    assert lines["advance"].endswith(" m") and lines["tau_u"].endswith(" non-dim.")
    md = (tmp_path / "t" / "manoeuvre.md").read_text()
    assert f"√(L/g) = {math.sqrt(76.2 / 9.81):.4g} s" in md and "non-dimensional" in md
