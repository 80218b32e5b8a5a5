"""What the feasibility oracle's robust plan needs (docs/feasibility.md, "Two kinds of plan").

    .venv/bin/python benchmarks/feasibility_plans.py [CASE]

Decides the stress study's ``actuator`` family case CASE (default 170; base ``robust-I``) over
its whole horizon with one round of a single kind of plan at a time — the nominal plan, the
robust plan, and the robust plan less one of its three changes — with the scenario's HLQ and
with both quantizers off, and prints the predicted and the replayed max R_n of each.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from usvtrack.studies import feasibility as F
from usvtrack.studies.montecarlo import stress_text
from usvtrack.studies.study import loads_study

KINDS = (F.NOMINAL, F.ROBUST,
         F.PlanKind("robust, no speed term", 0.3, 0.0, 0.01),
         F.PlanKind("robust, 10 % headroom", 0.1, 1.0, 0.01),
         F.PlanKind("robust, nominal LQR", 0.3, 1.0, F.TRACK_SHARE))


def main(case: int = 170) -> None:
    base = loads_study(stress_text("actuator", base="robust-I")).case(case)[0]
    print(f"actuator case {case}: tau_u_max {base.actuator.tau_u_max:.3f} N, tau_r_max "
          f"{base.actuator.tau_r_max:.3f} N m, horizon {base.simulation.T:g} s, one round each")
    print("| plan | quantizers | predicted max R_n | replay max R_n | verdict | wall [s] |")
    print("|---|---|---|---|---|---|")
    for quant in ("hlq", "none"):
        s = base if quant == "hlq" else base.set_all([("quantizer.u.kind", "none"),
                                                       ("quantizer.r.kind", "none")])
        for kind in KINDS:
            F.PLAN_KINDS = (kind,)
            t0 = time.perf_counter()
            with tempfile.TemporaryDirectory() as d:
                doc = F.feasibility(s, Path(d), rounds=1)
            r = doc["rounds"][0]
            print(f"| {kind.name} | {quant} | {r['predicted_max_R_n']:.3f} | "
                  f"{r['replay_max_R_n'] or float('inf'):.3g} | {doc['verdict']} | "
                  f"{time.perf_counter() - t0:.0f} |", flush=True)


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 170)
