"""What ``controller.gain_scaling = "authority"`` does (docs/controllers.md, "Gains that scale
with the hull"): the first sample's commands, the outcome and the rule's factors on the
CyberShip II and Otter presets, then the stress study's ``actuator`` family with and without.

    .venv/bin/python benchmarks/hull_scaling.py

Each preset is changed in nothing but ``controller.name`` (``paper``, ``robust``) and
``controller.gain_scaling``; the family is the 200 cases of ``usvtrack montecarlo --suite stress
--families actuator --controller robust`` (seed 20261213), each also run with the rule.
"""

from __future__ import annotations

import collections
import time

import numpy as np

import usvtrack
from usvtrack.config import preset
from usvtrack.control.hull import authority
from usvtrack.studies.montecarlo import stress_text
from usvtrack.studies.study import loads_study

PRESETS = ("cs2-circle", "cs2-lemniscate-current", "otter-waypoints-gauss-markov")


def presets() -> None:
    print("| law | preset | gain_scaling | first tau_u/limit | first tau_r/limit | status | "
          "t_end (s) | max R_n |")
    print("|---|---|---|---|---|---|---|---|")
    for law in ("robust", "paper"):
        for name in PRESETS:
            base = preset(name).set("controller.name", law)
            lim = np.array(base.command_limits(), dtype=float)
            for rule in ("none", "authority"):
                s = base.set("controller.gain_scaling", rule)
                first = usvtrack.simulate(s.set("simulation.T", 0.01))
                ratio = np.abs([first["tau_u"][0], first["tau_r"][0]]) / lim
                r = usvtrack.simulate(s).summary
                print(f"| {law} | {name} | {rule} | {ratio[0]:.3g} | {ratio[1]:.3g} | "
                      f"{r['status']} | {r['t_end']:.2f} | {r['max_R_n']:.3f} |", flush=True)
            if law == "robust":
                nominal = base.component("controller").nominal(base.controller, base)
                print(f"|  | {name} | {authority(base.controller, base, nominal).summary()} "
                      "| | | | | |")


def family() -> None:
    study = loads_study(stress_text("actuator", base="robust-I"))
    cases = [study.case(k)[0] for k in range(study.n_cases)]
    for rule in ("none", "authority"):
        t0 = time.perf_counter()
        runs = usvtrack.simulate_batch([c.set("controller.gain_scaling", rule) for c in cases],
                                       workers=2)
        count = collections.Counter(r["status"] for r in runs)
        print(f"actuator family, robust-I, gain_scaling = {rule}: "
              + ", ".join(f"{k} {v}" for k, v in count.most_common())
              + f" of {len(runs)} ({time.perf_counter() - t0:.0f} s)", flush=True)


if __name__ == "__main__":
    presets()
    family()
