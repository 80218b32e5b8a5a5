"""The command line end to end: config → run → outputs, bad input → one line and exit 2,
numerical failure → exit 1 with outputs kept, and `usvtrack paper`."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import pandas as pd
import pytest

REQUIRED = ("t, x, y, psi, u, v, r, x_d, y_d, psi_d, R_e, b1, psi_e, u_e, r_e, tau_u, tau_r, "
            "Q_tau_u, Q_tau_r, beta1_hat, D1_hat, lambda1_hat, beta2_hat, D2_hat, "
            "lambda2_hat").split(", ")
SUMMARY = ("status", "message", "t_end", "max_R_n", "rms_R_e_last_50s", "transmissions_u",
           "transmissions_r", "samples")


def cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "usvtrack", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, timeout=600)


def _shorten(text: str, T: float) -> str:
    return text.replace("T = 200.0", f"T = {T}")


def test_config_then_run(tmp_path):
    p = cli("config", "paper-II")
    assert p.returncode == 0, p.stderr
    cfg = tmp_path / "my.toml"
    cfg.write_text(_shorten(p.stdout, 3.0))
    out = tmp_path / "out"
    r = cli("run", cfg, "--out", out, "--log-every", "10", "--record", "csv")
    assert r.returncode == 0, r.stderr
    assert "ok" in r.stdout
    with open(out / "timeseries.csv") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    for col in REQUIRED:
        assert col in header, col
    assert len(rows) - 1 == 3000 // 10 + 1
    summary = json.loads((out / "summary.json").read_text())
    for key in SUMMARY:
        assert key in summary, key
    assert summary["samples"] == 3001 and summary["status"] == "ok"
    assert (out / "config.toml").read_text().count("[quantizer.") == 2
    for fig in ("fig2_trajectory.png", "fig3_position_errors.png", "fig8_forces.png"):
        assert (out / fig).stat().st_size > 10_000
    # the resolved config reruns to the same summary
    again = cli("run", out / "config.toml", "--out", tmp_path / "again", "--no-figures")
    assert again.returncode == 0
    assert json.loads((tmp_path / "again" / "summary.json").read_text()) == summary


@pytest.mark.parametrize("patch, field", [
    (("delta = 0.01", "delta = 1.5"), "quantizer.u.delta"),
    (("m11 = 1.1274", "m11 = -1.0"), "vessel.m11"),
    (("k2 = 20.0", "k2 = 20.0\nk22 = 1.0"), "controller.k22"),
    (("b0 = 30.0", "b0 = 3.0"), "performance.b0"),
    (("[simulation]", "[simulation\n"), "(file)"),
])
def test_bad_file_one_line_exit_2(tmp_path, patch, field):
    text = cli("config", "paper-I").stdout.replace(*patch, 1)
    f = tmp_path / "bad.toml"
    f.write_text(text)
    r = cli("run", f, "--out", tmp_path / "o")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert field in lines[0] and "Traceback" not in r.stderr
    assert not (tmp_path / "o" / "summary.json").exists()


@pytest.mark.parametrize("args", [
    ("run", "nonexistent.toml", "--out", "o"),
    ("config", "paper-V"),
    ("run", "paper-I", "--out", "o", "--log-every", "0"),
    ("frobnicate",),
])
def test_bad_arguments_exit_2(tmp_path, args):
    r = cli(*args, cwd=tmp_path)
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "Traceback" not in r.stderr


def test_failed_run_keeps_outputs(tmp_path):
    """Scenario II diverges; the run still writes everything up to that sample, exit 1."""
    out = tmp_path / "II"
    r = cli("run", "paper-II", "--out", out, "--log-every", "100", "--no-figures")
    assert r.returncode == 1
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "diverged" and s["t_end"] < 200
    assert s["failure"]["t"] == s["t_end"]
    n = len(pd.read_parquet(out / "timeseries.parquet"))
    assert n == (s["samples"] - 1) // 100 + 1


def test_presets_and_version():
    r = cli("presets")
    assert r.returncode == 0 and r.stdout.count("paper-") == 4
    assert cli("--version").stdout.startswith("usvtrack ")


def test_paper_command(tmp_path):
    out = tmp_path / "paper"
    r = cli("paper", "--out", out)
    assert r.returncode == 0, r.stderr
    report = (out / "report.md").read_text()
    for sc in ("I", "II", "III", "IV"):
        assert f"## Scenario {sc}" in report
        for run in (f"paper-{sc}", f"paper-{sc}-none"):
            s = json.loads((out / run / "summary.json").read_text())
            assert s["status"] in ("ok", "pp_violated", "singular", "diverged")
            assert (out / run / "fig8_forces.png").exists()
            assert (out / run / "timeseries.csv").exists()
    assert (out / "figures" / "fig2_trajectory.png").exists()
    # the report states, per scenario, whether the paper's claim reproduced
    sI = json.loads((out / "paper-I" / "summary.json").read_text())
    sII = json.loads((out / "paper-II" / "summary.json").read_text())
    assert sI["status"] == "ok" and "**Reproduces**" in report
    if sII["status"] != "ok":
        assert "**Does not reproduce**" in report
        assert "Where the published law fails" in report and "psi_r_dot" in report
