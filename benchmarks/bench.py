"""usvtrack benchmarks: speed and memory of single runs and batches, measured, never assumed.

    python benchmarks/bench.py                 # full table (about 4.5 minutes on 2 cores)
    python benchmarks/bench.py --quick         # smaller batches and study
    python benchmarks/bench.py --save b.json   # keep the numbers
    python benchmarks/bench.py --baseline b.json   # add a column comparing with saved numbers

Every speed is also given as a ratio to the plain pure-Python reference of the same per-sample
equations (``reference.py``), timed in the same run on the same machine. Batches and studies
run in fresh processes so that their peak memory (this process and its workers) is their own;
each is also run the way 0.2 ran it (case by case) in the same run, for the ratio. A study's
rate counts the run, not its validation before it (printed beside it).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))


def _py(code: str, env: dict | None = None) -> str:
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={**os.environ, **(env or {})}, check=True)
    return out.stdout.strip()


def import_time(n: int = 5) -> float:
    code = ("import time; t=time.perf_counter(); import usvtrack; usvtrack.simulate; "
            "print(time.perf_counter()-t)")  # the package loads its names on first use
    return statistics.median(float(_py(code)) for _ in range(n))


#: a combination of components other than the paper's: open loop, calm water, no quantizer
OTHER = ("s=s.set('controller.name', 'open-loop').set('disturbance.kind', 'none')"
         ".set('quantizer.u.kind', 'none').set('quantizer.r.kind', 'none');")


def first_call(env: dict | None = None, change: str = "") -> float:
    """Wall time of the first simulate() in a new process (import excluded); ``change`` edits
    the scenario ``s`` (another combination of components) before the timer starts."""
    code = ("import time, usvtrack; s=usvtrack.paper_scenario('I');"
            "s=s.replace(simulation=s.simulation.replace(T=0.01));" + change +
            "f=usvtrack.simulate; t=time.perf_counter(); f(s); print(time.perf_counter()-t)")
    return float(_py(code, env))


def batch_configs(n: int, T: float, seed: int = 0):
    """Monte-Carlo-style cases around Scenario I: initial position 2-20 m from the target in any
    direction, roughly facing it, disturbance amplitude and quantizer density drawn per case."""
    import numpy as np

    import usvtrack
    try:
        from usvtrack.control.quantizer import HysteresisLogQuantizer
    except ImportError:  # version 0.1
        from usvtrack.quantizer import HysteresisLogQuantizer

    rng = np.random.default_rng(seed)
    base = usvtrack.paper_scenario("I")
    base = base.replace(simulation=base.simulation.replace(T=T))
    out = []
    for _ in range(n):
        d, b = rng.uniform(2.0, 20.0), rng.uniform(-np.pi, np.pi)
        q = HysteresisLogQuantizer(delta=float(rng.uniform(0.005, 0.2)),
                                   tau_min=float(rng.uniform(0.001, 0.02)))
        out.append(base.replace(
            initial=base.initial.replace(x=float(0.5 + d * np.cos(b)), y=float(d * np.sin(b)),
                                         psi=float(b + np.pi + rng.uniform(-0.5, 0.5))),
            disturbance=base.disturbance.replace(k_d=float(rng.uniform(0.0, 0.05))),
            quantizer_u=q, quantizer_r=q))
    return out


def _per_case(cfgs, workers: int | None) -> list:
    """The batch path before compiled rows (0.2): one Python call of the kernel per case, in
    chunks of 16 over a pool of worker processes."""
    from usvtrack.sim.batch import process_pool

    workers = workers or os.cpu_count() or 1
    if workers == 1:
        return _summaries(cfgs)
    chunks = [cfgs[i:i + 16] for i in range(0, len(cfgs), 16)]
    with process_pool(workers) as pool:
        return [s for part in pool.map(_summaries, chunks) for s in part]


def _summaries(chunk) -> list:
    from usvtrack.sim.batch import run_summary

    return [run_summary(c) for c in chunk]


def child_batch(n: int, T: float, workers: int | None, mode: str = "rows") -> None:
    """Run one batch and print its timing and peak memory as JSON (runs in a fresh process).
    ``mode``: ``rows`` (simulate_batch: the vectorised block over array rows), ``scalar``
    (the same rows case after case, ``vectorised=False``: the batch path of 0.5) or
    ``per-case``."""
    import usvtrack

    cfgs = batch_configs(n, T)
    warm = cfgs[0].replace(simulation=cfgs[0].simulation.replace(T=0.01))
    usvtrack.simulate_batch([warm], workers=1, vectorised=True)  # load the kernels
    usvtrack.simulate_batch([warm], workers=1, vectorised=False)
    usvtrack.simulate(warm)
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.perf_counter()
    if mode in ("rows", "scalar"):
        summaries = usvtrack.simulate_batch(cfgs, workers=workers, vectorised=mode == "rows")
    else:
        summaries = _per_case(cfgs, workers)
    dt = time.perf_counter() - t0
    steps = sum(s["samples"] for s in summaries)
    print(json.dumps({
        "cases": n, "seconds": dt, "vehicle_steps": steps,
        "rss_self_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "rss_before_mb": rss0 / 1024,
        "rss_children_mb": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024,
        "ok": sum(s["status"] == "ok" for s in summaries),
    }))


STUDY = """
[study]
name = "short-{n}"
base = "paper-I"
seed = 20261213
replicates = {n}
[set]
"simulation.T" = {T}
[[vary]]
polar = {{ distance = [0.5, 25.0], bearing = [-3.1416, 3.1416], heading = [-1.0472, 1.0472] }}
[[vary]]
field = "initial.u"
uniform = [-0.5, 0.5]
[[vary]]
field = "disturbance.k_d"
uniform = [0.0, 0.05]
[[vary]]
field = "quantizer.u.delta"
uniform = [0.005, 0.2]
[[vary]]
field = "quantizer.r.delta"
uniform = [0.005, 0.2]
"""


def child_study(n: int, T: float, workers: int | None, arrays: bool) -> None:
    """Run one study of ``n`` cases of horizon ``T`` (the Monte Carlo around Scenario I) into a
    temporary store and print its timing and peak memory as JSON (in a fresh process)."""
    from usvtrack.studies.study import loads_study
    from usvtrack.studies.sweep import run_study

    with tempfile.TemporaryDirectory() as tmp:
        warm = loads_study(STUDY.format(n=4, T=T), tmp)
        run_study(warm, Path(tmp) / "warm", workers=1, progress=False, arrays=arrays)
        rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        t0 = time.perf_counter()
        study = loads_study(STUDY.format(n=n, T=T), tmp)  # validated: see Study.validate
        t1 = time.perf_counter()
        res = run_study(study, Path(tmp) / "out", workers=workers, progress=False,
                        arrays=arrays)
        dt = time.perf_counter() - t1
    print(json.dumps({
        "cases": n, "seconds": dt, "validation_s": t1 - t0, "finished": res["finished"],
        "rss_self_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "rss_before_mb": rss0 / 1024,
        "rss_children_mb": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024,
    }))


def paper_time() -> dict:
    """``usvtrack paper`` with a warm cache (run twice, the second timed): wall time and its
    own split line."""
    exe = Path(sys.executable).with_name("usvtrack")
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([str(exe), "paper", "--out", f"{tmp}/a"], capture_output=True, check=True)
        t0 = time.perf_counter()
        out = subprocess.run([str(exe), "paper", "--out", f"{tmp}/b"], capture_output=True,
                             text=True, check=True).stdout
        wall = time.perf_counter() - t0
    split = next((ln for ln in out.splitlines() if ln.startswith("time:")), "")
    return {"value": wall, "unit": "s", "split": split}


def vector_env(copies: int = 64, frame_skip: int = 100, steps: int = 200) -> dict:
    """The Gymnasium vector environment's rate: ``copies`` copies of paper-I stepped together,
    ``frame_skip`` samples per step, ``steps`` steps after a warm-up (best of 3), in
    vehicle-samples per second; also the single environment's steps per second (frame_skip 1),
    the figure an RL library's loop sees per environment."""
    code = f"""
import time, json, numpy as np, usvtrack
from usvtrack.envs import TrackingEnv, TrackingVectorEnv
s = usvtrack.paper_scenario("I")
v = TrackingVectorEnv({copies}, s, frame_skip={frame_skip})
v.reset(seed=0); a = np.zeros(({copies}, 2), dtype=np.float32); v.step(a)
best = 1e9
for _ in range(3):
    v.reset(seed=0); t = time.perf_counter()
    for _ in range({steps}): v.step(a)
    best = min(best, time.perf_counter() - t)
e = TrackingEnv(s, frame_skip=1); e.reset(seed=0); e.step(np.zeros(2, dtype=np.float32))
t = time.perf_counter(); n = 20000
for _ in range(n): e.step(np.zeros(2, dtype=np.float32))
print(json.dumps({{"vector": {copies * frame_skip * steps} / best,
                   "single": n / (time.perf_counter() - t)}}))
"""
    out = json.loads(_py(code))
    return {"vector": {"value": out["vector"], "unit": "vehicle-samples/s",
                       "detail": {"copies": copies, "frame_skip": frame_skip}},
            "env_single": {"value": out["single"], "unit": "env steps/s", "detail": {}}}


def machine() -> str:
    """The machine's name, CPU and the versions that matter."""
    import numba

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as f:
            cpu = next(ln.split(":", 1)[1].strip() for ln in f if ln.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return (f"{platform.node()}: {cpu}, {os.cpu_count()} CPUs, Python "
            f"{platform.python_version()}, numba {numba.__version__}")


def single_run(reps: int = 11) -> dict:
    import usvtrack

    cfg = usvtrack.paper_scenario("I")
    usvtrack.simulate(cfg)
    wall = []
    for _ in range(reps):
        t0 = time.perf_counter()
        r = usvtrack.simulate(cfg)
        wall.append(time.perf_counter() - t0)
    steps = r.summary["samples"] - 1
    return {"seconds": statistics.median(wall), "best": min(wall), "steps": steps,
            "rows": len(r)}


def reference_speed(n_steps: int = 20000) -> float:
    import usvtrack
    from reference import simulate_reference

    cfg = usvtrack.paper_scenario("I")
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        simulate_reference(cfg, n_steps=n_steps, record=True)
        times.append(time.perf_counter() - t0)
    return n_steps / statistics.median(times)


def _child(extra: list[str], mode: str, args) -> dict:
    cmd = [sys.executable, __file__, *extra, "--mode", mode]
    if args.workers:
        cmd += ["--workers", str(args.workers)]
    return json.loads(subprocess.run(cmd, capture_output=True, text=True, check=True).stdout)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="batches of 1, 100, 1000")
    ap.add_argument("--batch-T", type=float, default=20.0,
                    help="horizon of each batch case [s] (default 20, Ts = 0.001)")
    ap.add_argument("--workers", type=int, default=None, help="batch workers (default: all)")
    ap.add_argument("--save", help="write the numbers as JSON")
    ap.add_argument("--baseline", help="JSON of an earlier run to compare with")
    ap.add_argument("--study-T", type=float, default=0.5,
                    help="horizon of each study case [s] (default 0.5, Ts = 0.001)")
    ap.add_argument("--child-batch", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--child-study", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--mode", default="rows", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child_batch is not None:
        child_batch(args.child_batch, args.batch_T, args.workers, args.mode)
        return 0
    if args.child_study is not None:
        child_study(args.child_study, args.study_T, args.workers, args.mode == "rows")
        return 0

    res: dict[str, dict] = {}
    print(f"machine: {machine()}", flush=True)
    ref = reference_speed()
    res["reference"] = {"value": ref, "unit": "steps/s"}
    res["import"] = {"value": import_time(), "unit": "s"}
    with tempfile.TemporaryDirectory() as cold:
        res["first_call_cold"] = {"value": first_call({"USVTRACK_CACHE_DIR": cold}), "unit": "s"}
    with tempfile.TemporaryDirectory() as cold:
        res["first_call_cold_other"] = {
            "value": first_call({"USVTRACK_CACHE_DIR": cold}, OTHER), "unit": "s"}
    res["first_call_warm"] = {"value": first_call(), "unit": "s"}
    first_call(change=OTHER)
    res["first_call_warm_other"] = {"value": first_call(change=OTHER), "unit": "s"}
    single = single_run()
    res["single_steps_per_s"] = {"value": single["steps"] / single["seconds"], "unit": "steps/s"}
    res["single_seconds"] = {"value": single["seconds"], "unit": "s"}
    res["single_best_seconds"] = {"value": single["best"], "unit": "s"}
    sizes = (1, 100, 1000) if args.quick else (1, 100, 10000)
    big = sizes[-1]
    # the big batch three ways, twice, interleaved: the best of each (this machine is shared,
    # and one run of a way can be 20 % slow for a minute, which a single run would report)
    big_runs = [(big, "rows"), (big, "scalar"), (big, "per-case")] * (1 if args.quick else 2)
    for n, mode in [*((n, "rows") for n in sizes[:-1]), *big_runs]:
        out = _child(["--child-batch", str(n), "--batch-T", str(args.batch_T)], mode, args)
        key = f"batch_{n}" + {"rows": "", "scalar": "_scalar", "per-case": "_per_case"}[mode]
        value = out["vehicle_steps"] / out["seconds"]
        print(f"  batch {n} ({mode}): {out['seconds']:.2f} s", flush=True)
        if key not in res or value > res[key]["value"]:
            res[key] = {"value": value, "unit": "vehicle-steps/s", "detail": out}
    n_study = 10000 if args.quick else 100000
    for n, mode in ((n_study, "rows"), (min(n_study, 10000), "per-case")):
        out = _child(["--child-study", str(n), "--study-T", str(args.study_T)], mode, args)
        key = "study" + ("" if mode == "rows" else "_per_case")
        res[key] = {"value": out["cases"] / out["seconds"], "unit": "cases/s", "detail": out}
        print(f"  study {n} ({mode}): {out['seconds']:.2f} s", flush=True)
    res["paper"] = paper_time()
    try:
        res.update(vector_env())
    except subprocess.CalledProcessError:  # gymnasium (the rl extra) not installed
        pass

    base = json.loads(Path(args.baseline).read_text()) if args.baseline else {}
    rows = [
        ("pure-Python reference (same equations)", "reference"),
        ("import usvtrack (and its simulate)", "import"),
        ("first simulate(), new process, cold cache (compile)", "first_call_cold"),
        ("  the same, open loop + calm water + no quantizer", "first_call_cold_other"),
        ("first simulate(), new process, warm cache", "first_call_warm"),
        ("  the same, open loop + calm water + no quantizer", "first_call_warm_other"),
        ("single 200 s run (200,000 steps, every sample logged), median", "single_seconds"),
        ("  the same, best of 11", "single_best_seconds"),
        ("single run speed (median)", "single_steps_per_s"),
        *[(f"batch of {n:,} cases x {args.batch_T:g} s (vectorised block)"
           + (", best of 2" if n == big and not args.quick else ""), f"batch_{n}")
          for n in sizes],
        (f"  {big:,} cases, compiled rows case after case (vectorised=False)",
         f"batch_{big}_scalar"),
        (f"  {big:,} cases, case by case (the 0.2 path, today's code)",
         f"batch_{big}_per_case"),
        (f"study of {res['study']['detail']['cases']:,} cases x {args.study_T:g} s (arrays)",
         "study"),
        (f"  {res['study_per_case']['detail']['cases']:,} cases, case by case (arrays=False)",
         "study_per_case"),
        ("usvtrack paper, warm cache, wall", "paper"),
        *([("Gymnasium vector env, 64 copies of paper-I, frame_skip 100", "vector"),
           ("  a single env, frame_skip 1, steps per second", "env_single")]
          if "vector" in res else []),
    ]
    head = f"{'measurement':<62} {'value':>11} {'unit':<16} {'x reference':>11}"
    if base:
        head += f" {'baseline':>14} {'change':>8}"
    print()
    print(head)
    print("-" * len(head))
    for label, key in rows:
        v, unit = res[key]["value"], res[key]["unit"]
        ratio = (f"{v / ref:11.1f}" if unit.endswith("steps/s") and key != "reference"
                 else " " * 11)
        line = f"{label:<62} {v:11.4g} {unit:<16} {ratio}"
        if base and key in base:
            b = base[key]["value"]
            line += f" {b:14.4g} {v / b:7.2f}x"
        print(line)
    print()
    for key in [f"batch_{n}" for n in sizes] + [f"batch_{big}_scalar", f"batch_{big}_per_case",
                                                 "study",
                                                 "study_per_case"]:
        d = res[key]["detail"]
        done = (f"{d['ok']} ok of {d['cases']}" if "ok" in d
                else f"{d['finished']} of {d['cases']} finished, validated in "
                     f"{d['validation_s']:.2f} s before the run")
        print(f"{key:>18}: peak RSS main {d['rss_self_mb']:.0f} MB (before "
              f"{d['rss_before_mb']:.0f} MB), largest worker {d['rss_children_mb']:.0f} MB, "
              f"{done}")
    b, s = res[f"batch_{big}"]["value"], res[f"batch_{big}_per_case"]["value"]
    print(f"vectorised block / compiled rows case after case, same run: "
          f"{b / res[f'batch_{big}_scalar']['value']:.2f}x")
    print(f"vectorised block / case by case, same run: batch {b / s:.2f}x, study "
          f"{res['study']['value'] / res['study_per_case']['value']:.2f}x")
    print(f"usvtrack paper: {res['paper']['split']}")
    if "vector" in res:
        print(f"vector env / single env (frame_skip 1), vehicle-samples per second, same run: "
              f"{res['vector']['value'] / res['env_single']['value']:.0f}x")
    if args.save:
        Path(args.save).write_text(json.dumps(res, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
