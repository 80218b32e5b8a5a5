"""Fair tuning: a seeded random search over a controller's declared gain ranges, run as studies.

``usvtrack tune CONTROLLER --suite SUITE --out DIR`` draws ``candidates`` gain sets from the
ranges the controller declares (``Controller.tuning``: uniform, or log-uniform), evaluates every
candidate on each of the suite's training scenarios (``role = "train"`` or ``"both"``; one study
per scenario in ``DIR/studies/``, so the search resumes and runs on Dask; candidate ``k`` draws
the same gains in every study, from the seed), and writes the best as a TOML fragment
``DIR/tuned.toml`` (``[controller]`` with its name and gains, its provenance in comments) that a
suite names with ``gains = "…"``. The component's default gains are scored too; a search that
finds nothing better keeps them, and says so.

``--vessel NAME`` tunes for one vessel model: only the training scenarios whose vessel is
``NAME`` are used, and a suite names the fragment for that vessel
(``[controllers.LABEL.gains]``, ``NAME = "…"``: :mod:`usvtrack.studies.benchmark`), so that
each scenario runs with the gains tuned for its own vessel.

The score of a candidate is the mean over the training scenarios of

    iae / (R_e(0) · T)        if the run completed (status ok), plus 1 if R_e left b1(t),
    10 + (1 − t_end / T)      if it ended early,

so every completed run beats every failed one, an earlier failure is worse, and the completed
ones are ranked by their error integral normalised by the initial distance and the horizon.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from ..config import _fmt
from ..control import CONTROLLERS
from ..core.files import atomic_file
from ..core.params import ConfigError
from ..sim.batch import run_summary
from .benchmark import Suite, SuiteScenario, base_ref, check_study_components, load_suite
from .study import loads_study
from .sweep import open_store, run_study

__all__ = ["run_tuning", "score", "training_scenarios"]

FAILED = 10.0


def score(summary: dict[str, Any], R_e0: float, T: float) -> float:
    """The score of one run (smaller is better; see the module docstring)."""
    if summary["status"] != "ok":  # a case that raised (status error) has no t_end: at 0
        t_end = summary.get("t_end")
        return FAILED + (1.0 - (0.0 if t_end is None else float(t_end)) / T)
    s = float(summary["iae"]) / (max(R_e0, 1e-9) * T)
    return s + (1.0 if float(summary["max_R_n"]) >= 1.0 else 0.0)


def _ranges(controller: str) -> dict[str, tuple[float, float, str]]:
    comp = CONTROLLERS.get(controller, "CONTROLLER")
    if not comp.tuning:
        raise ConfigError("CONTROLLER", controller, "declares no tunable gains "
                          "(Controller.tuning); tunable: " + ", ".join(
                              n for n, c in CONTROLLERS.items() if c.tuning))
    return comp.tuning


def _study_text(suite: Suite, sc: SuiteScenario, controller: str, candidates: int,
                seed: int) -> str:
    fixed = list(sc.changes) + ([("simulation.T", suite.horizon)] if suite.horizon else [])
    fixed += [("simulation.log_every", 1_000_000), ("controller.name", controller)]
    lines = ["[study]", f"name = {_fmt(f'tune-{controller}-{sc.name}')}",
             f"base = {_fmt(base_ref(suite, sc))}", f"seed = {seed}",
             f"replicates = {candidates}", "", "[set]"]
    lines += [f"{_fmt(k)} = {_fmt(v)}" for k, v in fixed]
    for name, (lo, hi, scale) in _ranges(controller).items():
        kind = "loguniform" if scale == "log" else "uniform"
        lines += ["", "[[vary]]", f'field = "controller.{name}"', f"{kind} = [{lo!r}, {hi!r}]"]
    return "\n".join(lines) + "\n"


def training_scenarios(suite: Suite, vessel: str | None = None) -> tuple[SuiteScenario, ...]:
    """The suite's training scenarios, those of vessel model ``vessel`` only if given (a
    ConfigError naming the vessels that have some if it has none)."""
    train = suite.of_role("train")
    if not train:
        raise ConfigError("--suite", suite.name, "has no training scenarios (role = \"train\" "
                          "or \"both\")")
    if vessel is None:
        return train
    mine = tuple(sc for sc in train if suite.vessel_of(sc) == vessel)
    if not mine:
        have = sorted({suite.vessel_of(sc) for sc in train})
        raise ConfigError("--vessel", vessel, f"has no training scenario in suite {suite.name}; "
                          f"vessels with training scenarios: {', '.join(have)}")
    return mine


def run_tuning(controller: str, suite: Suite | str, out: str | Path, *, candidates: int = 64,
               seed: int = 2026, workers: int | None = None, dask: str | None = None,
               dask_timeout: float = 10.0, progress: bool = False,
               vessel: str | None = None) -> dict[str, Any]:
    """Search ``controller``'s gains on the suite's training scenarios (those of ``vessel``
    only, if given); writes ``out/tuned.toml`` and ``out/tuning.md`` and returns the best
    candidate."""
    suite = suite if isinstance(suite, Suite) else load_suite(suite)
    ranges = _ranges(controller)
    train = training_scenarios(suite, vessel)
    out = Path(out)
    studies = [(sc, loads_study(_study_text(suite, sc, controller, candidates, seed),
                                suite.root)) for sc in train]
    if out.exists() and not out.is_dir():
        raise ConfigError("--out", str(out), "must be a directory (a file of that name exists)")
    check_study_components(studies)  # e.g. CasADi for mpc: one line, nothing made
    scores = [0.0] * candidates
    defaults = 0.0
    for i, (sc, study) in enumerate(studies):
        if progress:  # a line per training scenario, its study's progress under it
            print(f"tune {controller}: training scenario {i + 1}/{len(studies)} {sc.name}, "
                  f"{study.n_cases} candidates", file=sys.stderr, flush=True)
        run_study(study, out / "studies" / sc.name, workers=workers, dask=dask,
                  dask_timeout=dask_timeout, progress=progress)
        with open_store(out / "studies" / sc.name) as store:
            frame = store.frame().sort_values("idx")
        T, R_e0 = study.base.simulation.T, study.base.R_e0
        for k, row in enumerate(frame.to_dict("records")):
            scores[k] += score(row, R_e0, T) / len(studies)
        defaults += score(run_summary(study.base), R_e0, T) / len(studies)
    best = min(range(candidates), key=lambda k: scores[k])
    gains = _gains_of(studies[0][1], best, ranges) if scores[best] < defaults else {}
    result = {"controller": controller, "best": best, "score": scores[best],
              "default_score": defaults, "gains": gains, "improved": bool(gains),
              "vessel": vessel}
    _write(out, suite, controller, candidates, seed, train, result, scores)
    return result


def _gains_of(study, k: int, ranges: dict) -> dict[str, float]:
    _, values, _ = study.case(k)
    return {n: float(values[f"controller.{n}"]) for n in ranges}


def _write(out: Path, suite: Suite, controller: str, candidates: int, seed: int, train,
           result: dict[str, Any], scores: list[float]) -> None:
    names = ", ".join(sc.name for sc in train)
    for_vessel = f" --vessel {result['vessel']}" if result["vessel"] else ""
    head = [f"# tuned by: usvtrack tune {controller} --suite {suite.name}{for_vessel} "
            f"--candidates {candidates} --seed {seed}",
            f"# training scenarios: {names}",
            f"# score (docs/benchmark.md): {result['score']:.6g} for candidate "
            f"{result['best']}; the defaults score {result['default_score']:.6g}"]
    if not result["improved"]:
        head.append("# no candidate beat the defaults: the defaults are kept")
    body = ["[controller]", f"name = {_fmt(controller)}"]
    body += [f"{k} = {v!r}" for k, v in result["gains"].items()]
    with atomic_file(out / "tuned.toml") as tmp:
        tmp.write_text("\n".join(head + body) + "\n", encoding="utf-8")
    order = sorted(range(len(scores)), key=lambda k: scores[k])[:10]
    md = [f"# Tuning of {controller} on suite {suite.name}", "", f"Training scenarios: {names}; "
          f"{candidates} candidates drawn with seed {seed}; defaults score "
          f"{result['default_score']:.6g}.", "", "| rank | candidate | score |", "|---|---|---|"]
    md += [f"| {i + 1} | c{k:06d} | {scores[k]:.6g} |" for i, k in enumerate(order)]
    with atomic_file(out / "tuning.md") as tmp:
        tmp.write_text("\n".join(md) + "\n", encoding="utf-8")
