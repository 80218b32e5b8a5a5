"""The feasibility oracle on a stress family's failed cases: is a bound the law lost there one
that an admissible input could have kept?

    .venv/bin/python benchmarks/stress_feasibility.py [FAMILY] [SAMPLE] [BASE] [WORKERS]

Default: family ``actuator``, 6 cases, base ``robust-I`` (the stress suite's law), 1 worker.
Runs the family's 200 cases (the study of ``usvtrack montecarlo --suite stress``), draws
``SAMPLE`` of those that did not end ``ok`` (seed 0; ``all``: every one of them) and decides
each (``usvtrack feasibility``'s defaults, cached per scenario), ``WORKERS`` at a time;
prints a row per decided case and the count of each verdict. A case the law kept needs no
oracle: its run is a witness.
"""

from __future__ import annotations

import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

import usvtrack
from usvtrack.studies.feasibility import cached_verdict
from usvtrack.studies.montecarlo import stress_text
from usvtrack.studies.study import loads_study


def _cases(family: str, base: str) -> list:
    study = loads_study(stress_text(family, base=base))
    return [study.case(k)[0] for k in range(study.n_cases)]


def _decide(job: tuple[str, str, int]) -> tuple[int, dict, float]:
    family, base, k = job
    t0 = time.perf_counter()
    v = cached_verdict(loads_study(stress_text(family, base=base)).case(k)[0])
    return k, v, time.perf_counter() - t0


def main(family: str = "actuator", sample: str = "6", base: str = "robust-I",
         workers: int = 1) -> None:
    cases = _cases(family, base)
    runs = usvtrack.simulate_batch(cases, workers=1)
    failed = [k for k, r in enumerate(runs) if r["status"] != "ok"]
    n = len(failed) if sample == "all" else min(int(sample), len(failed))
    print(f"family {family}, base {base}: {len(cases) - len(failed)}/{len(cases)} ok; "
          f"deciding {n} of the {len(failed)} others" + ("" if sample == "all" else " (seed 0)"))
    pick = (failed if sample == "all" else
            sorted(np.random.default_rng(0).choice(failed, n, replace=False)))
    counts: dict[str, int] = {}
    with ProcessPoolExecutor(workers) as pool:
        for k, v, wall in pool.map(_decide, [(family, base, int(k)) for k in pick]):
            counts[v["verdict"]] = counts.get(v["verdict"], 0) + 1
            w = (v.get("witness") or {}).get("max_R_n")
            plan = (v.get("solver") or {}).get("plan", "-")
            print(f"case {k:3d}: {runs[k]['status']:>11s} at {runs[k]['t_end']:7.2f} s -> "
                  f"{v['verdict']:>10s} (witness max R_n "
                  f"{float('nan') if w is None else w:.3f}, {plan} plan), {wall:.0f} s",
                  flush=True)
    print("verdicts of the cases the law lost: "
          + ", ".join(f"{c} {key}" for key, c in sorted(counts.items())) + f" (of {n})")


if __name__ == "__main__":
    a = sys.argv[1:]
    main(a[0] if a else "actuator", a[1] if len(a) > 1 else "6",
         a[2] if len(a) > 2 else "robust-I", int(a[3]) if len(a) > 3 else 1)
