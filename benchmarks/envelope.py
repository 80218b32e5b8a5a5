"""Each benchmark scenario of a suite against its vessel's envelope (usvtrack.studies.envelope,
docs/benchmark.md "Inside each vessel's envelope"); prints a Markdown table.

    .venv/bin/python benchmarks/envelope.py [SUITE]

SUITE: a suite name or file (default ``standard``). Add ``--presets`` to check the presets
instead.
"""

from __future__ import annotations

import math
import sys
import time

from usvtrack.config import PRESETS, preset
from usvtrack.studies.benchmark import load_suite
from usvtrack.studies.envelope import check


def _f(x: float, fmt: str = ".3g") -> str:
    return "–" if not math.isfinite(x) else format(x, fmt)


def scenarios(args: list[str]):
    if "--presets" in args:
        return [(name, preset(name)) for name in PRESETS]
    suite = load_suite(args[0] if args else "standard")
    return [(sc.name, suite.scenario_of(sc)) for sc in suite.of_role("test")]


def main(args: list[str]) -> None:
    t0 = time.perf_counter()
    print("| scenario | vessel | V / u_max | max ψ̇_d / r_turn | speed gain / a_ahead | "
          "speed loss / a_brake | stop from V | b0/L | b_inf/L | (1/l) / (L/u_max) | inside |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name, s in scenarios(args):
        c = check(s)
        e, d = c["envelope"], c["demand"]
        print(f"| `{name}` | `{s.component_name('vessel')}` | {_f(d.V)} / {_f(e.u_max)} | "
              f"{_f(d.r)} / {_f(e.r_turn)} | {_f(d.gain)} / {_f(e.a_ahead)} | "
              f"{_f(d.loss)} / {_f(e.a_brake)} | {_f(e.stop) if e.stop else '–'} | "
              f"{_f(c['b0_per_L'])} | "
              f"{_f(c['b_inf_per_L'])} | {_f(c['bound_time_per_L_time'])} | "
              f"{'yes' if c['inside'] else 'no: ' + ', '.join(c['outside'])} |", flush=True)
    print(f"\n{time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main(sys.argv[1:])
