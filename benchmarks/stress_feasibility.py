"""The feasibility oracle on a stress family's failed cases: is a bound the law lost there one
that an admissible input could have kept?

    .venv/bin/python benchmarks/stress_feasibility.py [FAMILY] [SAMPLE] [BASE] [WORKERS]
    .venv/bin/python benchmarks/stress_feasibility.py actuator certify robust-I 2

Default: family ``actuator``, 6 cases, base ``robust-I`` (the stress suite's law), 1 worker.
Runs the family's 200 cases (the study of ``usvtrack montecarlo --suite stress``), draws
``SAMPLE`` of those that did not end ``ok`` (seed 0; ``all``: every one of them; ``both``:
those that the paper's law, base ``paper-I``, loses too — the cases the stress table's last
column needs the oracle for, since a case either law keeps is witnessed by its run) and
decides each (``usvtrack feasibility``'s defaults, cached per scenario), ``WORKERS`` at a
time; prints a row per decided case and the count of each verdict. A case the law kept needs
no oracle: its run is a witness.

``SAMPLE = certify``: the cases of ``both``, the certificates only (no optimiser, a few
seconds each): per case, whether the speed envelope proves it with the energy bound alone and
with the impulse bound (docs/feasibility.md), and the largest gap ``|p_d(t) − p(0)| −
reach(t) − b1(t)`` over the horizon (> 0: proven).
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


def _certify(job: tuple[str, str, int]) -> tuple[int, bool, bool, float, float]:
    from usvtrack.studies import feasibility as fz

    family, base, k = job
    s = loads_study(stress_text(family, base=base)).case(k)[0]
    _, grid, N = fz.check_options(s, None, None)
    w = fz.world(s, grid, N)
    env, imp, both = fz.proof(s, w)
    x0 = s.initial
    gap = np.hypot(w.x_d - x0.x, w.y_d - x0.y) - fz.reach(env, w.t, imp) - w.b1
    return (k, fz.certificate(s, w, env) is not None, both is not None,
            float(gap.max()), float("nan") if both is None else both["t"])


def certify(family: str, base: str, pick: list[int], workers: int) -> None:
    print("case   energy  +impulse  max gap  proven at")
    gaps, proven = [], 0
    with ProcessPoolExecutor(workers) as pool:
        for k, e, b, gap, t in pool.map(_certify, [(family, base, int(k)) for k in pick]):
            gaps.append(gap)
            proven += b
            print(f"{k:4d}  {'yes' if e else 'no':>7s}  {'yes' if b else 'no':>8s}  {gap:7.2f}  "
                  f"{t:7.2f} s", flush=True)
    print(f"proven {proven} of {len(pick)}; largest gap: median {np.median(gaps):.2f}, "
          f"min {np.min(gaps):.2f}, max {np.max(gaps):.2f}")


def main(family: str = "actuator", sample: str = "6", base: str = "robust-I",
         workers: int = 1) -> None:
    cases = _cases(family, base)
    runs = usvtrack.simulate_batch(cases, workers=1)
    failed = [k for k, r in enumerate(runs) if r["status"] != "ok"]
    n_ok = len(cases) - len(failed)
    if sample in ("both", "certify"):
        other = usvtrack.simulate_batch(_cases(family, "paper-I"), workers=1)
        failed = [k for k in failed if other[k]["status"] != "ok"]
        print(f"family {family}: {len(failed)} cases lost by both base {base} and paper-I")
        if sample == "certify":
            return certify(family, base, failed, workers)
    n = len(failed) if sample in ("all", "both") else min(int(sample), len(failed))
    print(f"family {family}, base {base}: {n_ok}/{len(cases)} ok; "
          f"deciding {n} of the {len(failed)} others"
          + ("" if sample in ("all", "both") else " (seed 0)"))
    pick = (failed if sample in ("all", "both") else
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
