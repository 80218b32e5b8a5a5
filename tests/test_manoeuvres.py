"""Vessel models beyond the paper: manoeuvres, the open-loop file of every model, and the
controller's nominal model as a choice of the scenario."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

import usvtrack
from usvtrack.studies.manoeuvre import scenario, turning_numbers, zigzag_numbers

OPEN_LOOP = """
[vessel]
model = "{model}"
[initial]
x = 0.0
y = 0.0
psi = 0.0
u = 0.5
v = 0.0
r = 0.0
[disturbance]
kind = "none"
[performance]
b0 = 1000000.0
b_inf = 100000.0
[controller]
name = "open-loop"
tau_u = 2.0
tau_r = 0.3
[quantizer.u]
kind = "none"
[quantizer.r]
kind = "none"
[simulation]
Ts = 0.01
T = 60.0
"""
MODELS = list(usvtrack.components()["vessel"])


@pytest.mark.parametrize("model", MODELS)
def test_the_open_loop_file_runs_for_every_model(model, tmp_path):
    p = tmp_path / "ol.toml"
    p.write_text(OPEN_LOOP.format(model=model))
    r = subprocess.run([sys.executable, "-m", "usvtrack", "run", p, "--out", tmp_path / "o",
                        "--no-figures"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    res = usvtrack.simulate(usvtrack.load_config(p))
    assert res.ok and np.isfinite(res._data).all() and res["u"][-1] > 0


@pytest.mark.parametrize("model", MODELS)
def test_a_steady_turn_obeys_its_kinematics(model):
    """On the last full turn the diameter equals 2 V / r of the steady motion (a closed form of
    circular motion, not of the model)."""
    res = usvtrack.simulate(scenario(model, "turning-circle"))
    n = turning_numbers(res)
    assert n["advance"] > 0 and n["tactical_diameter"] > 0 and n["steady_diameter"] > 0
    r_ss = abs(res["r"][-1])
    assert n["steady_diameter"] == pytest.approx(2 * n["steady_speed"] / r_ss, rel=0.02)
    # the approach thrust holds the approach speed (the model's default): straight ahead
    s = scenario(model, "turning-circle", tau_r=1e-12, T=20.0)
    straight = usvtrack.simulate(s)
    assert straight["u"][-1] == pytest.approx(s.initial.u, rel=1e-4)


def test_zigzag_numbers_of_cybership2():
    res = usvtrack.simulate(scenario("cybership2", "zigzag"))
    n = zigzag_numbers(res, 10.0)
    psi = np.degrees(res["psi"])
    first = res.t[np.flatnonzero(psi >= 10.0)[0]]
    assert n["time_to_first_flip"] == pytest.approx(first, abs=0.02)
    assert n["overshoot_1"] > 0 and n["overshoot_2"] > 0 and n["note"] == ""


def test_an_unstable_model_is_said_to_be_so():
    n = zigzag_numbers(usvtrack.simulate(scenario("paper", "zigzag")), 10.0)
    assert n["overshoot_1"] is None and "directionally unstable" in n["note"]


def test_the_manoeuvre_command_writes_its_outputs(tmp_path):
    out = tmp_path / "tc"
    r = subprocess.run([sys.executable, "-m", "usvtrack", "manoeuvre", "supply",
                        "turning-circle", "--out", out, "--T", "200"], capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    assert "tactical_diameter" in r.stdout
    nums = json.loads((out / "manoeuvre.json").read_text())
    rec = pd.read_parquet(out / "timeseries.parquet")  # every 10th sample of the run
    psi = np.abs(rec["psi"].to_numpy() - rec["psi"].iloc[0])
    y = np.abs(rec["y"].to_numpy() - rec["y"].iloc[0])
    k = int(np.flatnonzero(psi >= math.pi)[0])  # the transfer at 180 deg, read off the record
    tactical = np.interp(math.pi, psi[k - 1:k + 1], y[k - 1:k + 1])
    assert nums["tactical_diameter"] == pytest.approx(tactical, rel=1e-3)
    last = rec[rec["t"] >= rec["t"].iloc[-1] - 2 * math.pi * nums["steady_diameter"] / 2
               / nums["steady_speed"]]  # the last full turn: its extent is the diameter
    assert nums["steady_diameter"] == pytest.approx(last["y"].max() - last["y"].min(), rel=0.02)
    assert f"{nums['tactical_diameter']:.4g}" in r.stdout
    assert {"manoeuvre.json", "manoeuvre.md", "manoeuvre.png"} <= {p.name for p in
                                                                   out.iterdir()}


def test_the_laws_nominal_model_is_a_choice_of_the_scenario():
    """tau_u = m11 lambda1_hat tau_u* (31): at t = 0 (nu = 0) doubling the assumed m11 doubles
    the first command exactly."""
    s = usvtrack.paper_scenario("I")
    s = s.replace(simulation=s.simulation.replace(T=0.01))
    a = usvtrack.simulate(s)
    b = usvtrack.simulate(s.replace(controller=s.controller.replace(m11=2 * s.vessel.m11)))
    assert b["tau_u"][0] == 2 * a["tau_u"][0] and b["tau_r"][0] == a["tau_r"][0]
    cs2 = s.set("vessel.model", "cybership2")
    assert cs2.component("controller").nominal(cs2.controller, cs2) == (25.8, 33.8, 2.76)
    r = usvtrack.simulate(cs2)
    assert math.isclose(r["tau_u"][0] / a["tau_u"][0], 25.8 / s.vessel.m11, rel_tol=1e-12)
