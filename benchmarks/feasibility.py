"""The feasibility oracle on the presets, beside each preset's own law, in one run.

    python benchmarks/feasibility.py                 # every preset
    python benchmarks/feasibility.py cs2-circle otter-waypoints-gauss-markov

For each preset: the law's run (status, max R_n) and the oracle's verdict at the preset's own
horizon with the default grid, margin and rounds (the witness's replayed max R_n, IPOPT's
status and iterations, the solve's and the whole decision's wall time, compilation included
the first time a combination is met), and the decision's cost as a ratio to one simulation of
the same scenario over the whole horizon (the witness's replay, compiled by then), both
measured in this run. Prints a Markdown table (docs/feasibility.md
quotes one).
"""

from __future__ import annotations

import os
import platform
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "src"))

import usvtrack  # noqa: E402
from usvtrack.config import PRESETS, load_config, preset  # noqa: E402
from usvtrack.studies.feasibility import feasibility  # noqa: E402


def main(names: list[str]) -> None:
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}")
    print()
    print("| preset | horizon [s] | grid [s] | law: status, max R_n | verdict "
          "| witness max R_n | IPOPT | solve [s] | wall [s] | one run [s] | wall / one run |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name in names:
        s = preset(name)
        law = usvtrack.simulate(s)
        t0 = time.perf_counter()
        with tempfile.TemporaryDirectory() as tmp:
            d = feasibility(s, Path(tmp))
            wall = time.perf_counter() - t0
            ws = (load_config(Path(tmp) / "witness.toml") if (d["witness"] or {}).get("file")
                  else None)
        t0 = time.perf_counter()  # one run over the horizon: the replay, compiled already
        usvtrack.simulate(ws if ws is not None else s)
        one = time.perf_counter() - t0
        w = d["witness"] or {}
        sol = d["solver"] or {}
        rounds = len(d["rounds"])
        ipopt = (f"{sol.get('status', '–')}, {sol.get('iterations', '–')} it."
                 + (f" ({rounds} rounds)" if rounds > 1 else ""))
        solve = sum(r["solve_wall_s"] for r in d["rounds"])
        wmax = w.get("max_R_n")
        print(f"| {name} | {d['horizon_s']:g} | {d['grid_s']:.3g} | {law.status}, "
              f"{law.summary['max_R_n']:.3f} | {d['verdict']} | "
              f"{'–' if wmax is None else format(wmax, '.3f')} | {ipopt} | {solve:.1f} | "
              f"{wall:.1f} | {one:.2f} | {wall / one:.0f}× |", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:] or list(PRESETS))
