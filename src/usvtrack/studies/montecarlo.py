"""The robustness Monte Carlo: ready studies and ``usvtrack montecarlo``.

Two suites. ``default`` (the robustness study): half the cases start anywhere within 25 m of the
target (uniform over the disc) roughly facing it (|ψ_e(0)| ≤ π/3); half within 10 m with any
heading. Every case draws ν(0) with |u|, |v| ≤ 0.5 and |r| ≤ 0.2, k_d ∈ [0, 0.05], and for each
channel δ ∈ [0.005, 0.2], τ_min ∈ [0.001, 0.02]. ``examples/montecarlo-facing.toml`` and
``examples/montecarlo-any-heading.toml`` are this module's :func:`study_text` for 1,000 cases (a
test keeps them identical).

``stress``: one study per family of :data:`FAMILIES`, each the facing half's draws with one
condition widened or changed (turning targets, stronger and faster disturbances, coarser
sampling, coarse quantizers, small final bounds, a 300 s horizon, model mismatch, far starts,
actuator limits). Every family has the suite's seed and draws the facing half's entries first,
in the same order, so case k of every family starts from the same uniform numbers as case k of
the facing half (common random numbers): a family's cases differ from the facing half's only in
the family's condition. ``examples/stress/<family>.toml`` are :func:`stress_text` for 200 cases
per family.
"""

from __future__ import annotations

import json
import math
import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..config import PRESETS, dumps
from ..core.files import atomic_dir, atomic_file
from ..core.params import ConfigError
from ..models.grades import GRADES, grade_settings, kalman_settings
from ..outputs.tables import write_table
from .study import Study, loads_study

__all__ = ["HALVES", "FAMILIES", "SUITES", "STATUSES", "Family", "study_text", "stress_text",
           "suite_studies", "run_montecarlo", "family_rows", "compare_table",
           "lost_verdicts", "VERDICTS", "wilson"]

HALVES = {
    "facing": dict(distance=25.0, heading=math.pi / 3, seed_offset=0,
                   what="anywhere within 25 m of the target (uniform over the disc), roughly "
                   "facing it\n# (|psi_e(0)| <= pi/3)"),
    "any-heading": dict(distance=10.0, heading=math.pi, seed_offset=1,
                        what="anywhere within 10 m of the target (uniform over the disc), with "
                        "any heading"),
}

#: the suites of ``usvtrack montecarlo --suite`` and their default cases (in all; per family)
SUITES = {"default": 1000, "stress": 200}

#: the statuses a case can end with, in table order
STATUSES = ("ok", "pp_violated", "saturated", "diverged", "singular", "error")

#: the draws every case makes besides its position: (field, low, high), uniform
_UNIFORM = (("initial.u", -0.5, 0.5), ("initial.v", -0.5, 0.5), ("initial.r", -0.2, 0.2),
            ("disturbance.k_d", 0.0, 0.05),
            ("quantizer.u.delta", 0.005, 0.2), ("quantizer.u.tau_min", 0.001, 0.02),
            ("quantizer.r.delta", 0.005, 0.2), ("quantizer.r.tau_min", 0.001, 0.02))


def _sensor_text(sensor: str, estimator: str) -> tuple[str, str]:
    """The ``[set]`` lines and the ``[[vary]]`` entry of navigation grade ``sensor`` (for the
    paper's vessel, :func:`usvtrack.models.grades.grade_settings`) and estimator ``estimator``
    (``none`` or ``kalman``, told the grade): each case draws its own sensor seed."""
    if sensor == "ideal" and estimator == "none":
        return "", ""
    sets = grade_settings(sensor, "paper") if sensor != "ideal" else []
    if estimator == "kalman":
        if sensor == "ideal":
            raise ConfigError("--estimator", estimator, "needs a --sensor other than ideal")
        sets += kalman_settings(sensor, "paper")
    lines = _set_lines(sets)
    vary = '\n[[vary]]\nfield = "sensor.seed"\nseed = true\n' if sensor != "ideal" else ""
    return lines, vary


def study_text(half: str, cases: int = 1000, seed: int = 20261213, base: str = "paper-I",
               sensor: str = "ideal", estimator: str = "none") -> str:
    """The study file of one half of a Monte Carlo of ``cases`` cases in all (``sensor``,
    ``estimator``: :func:`_sensor_text`)."""
    h = HALVES[half]
    n = cases // 2 if half == "facing" else cases - cases // 2
    pi = repr(math.pi)
    uniform = "".join(f'\n[[vary]]\nfield = "{f}"\nuniform = [{lo!r}, {hi!r}]\n'
                      for f, lo, hi in _UNIFORM)
    polar = (f"polar = {{ distance = [0.5, {h['distance']!r}], bearing = [-{pi}, {pi}], "
             f"heading = [-{h['heading']!r}, {h['heading']!r}], area = true }}")
    sets, vary = _sensor_text(sensor, estimator)
    sets = f"\n[set]\n{sets}" if sets else ""
    return f"""# Monte Carlo of the robustness study, half "{half}": {n} cases with the vessel
# {h['what']}; random body velocities, disturbance amplitude and quantizer settings.
#   usvtrack sweep THIS.toml --out DIR     then     usvtrack sweep report DIR
# (usvtrack montecarlo runs both halves.) Change `base` to run it for another scenario.

[study]
name = "mc-{half}"
base = "{base}"
seed = {seed + h['seed_offset']}
replicates = {n}
{sets}
[[vary]]
{polar}
{uniform}{vary}"""


# ----------------------------------------------------------------------------------------------
# the stress suite
# ----------------------------------------------------------------------------------------------
#: the paper vessel's inertias (Table 1), the centre of the inertia family's nominal values
_INERTIA = {"m11": 1.1274, "m22": 1.8902, "m33": 0.1278}


@dataclass(frozen=True)
class Family:
    """One family of the stress suite: the facing half's draws with ``draws`` replacing the
    entries of the same field (or appended), ``distance`` the polar distance range and
    ``fixed`` the ``[set]`` overrides.

    ``draws`` entries are ``(field, kind, arg)`` with ``kind`` one of the study's random kinds.
    """

    name: str
    what: str
    draws: tuple[tuple[str, str, Any], ...] = ()
    fixed: tuple[tuple[str, Any], ...] = ()
    distance: tuple[float, float] = (0.5, 25.0)


def _noise() -> tuple[tuple[str, Any], ...]:
    """The ``gaussian`` sensor with the RTK grade's white deviations (paper vessel's units)."""
    g = dict(grade_settings("rtk", "paper"))
    return (("sensor.kind", "gaussian"), ("sensor.sigma_x", g["sensor.sigma_pos"]),
            ("sensor.sigma_y", g["sensor.sigma_pos"]), ("sensor.sigma_psi", g["sensor.sigma_psi"]),
            ("sensor.sigma_u", g["sensor.sigma_u"]), ("sensor.sigma_v", g["sensor.sigma_v"]),
            ("sensor.sigma_r", g["sensor.sigma_r"]))


_NOISE = _noise()


def _inertia_draws() -> tuple[tuple[str, str, Any], ...]:
    return tuple((f"controller.{k}", "uniform", [round(0.7 * m, 6), round(1.3 * m, 6)])
                 for k, m in _INERTIA.items())


FAMILIES = {f.name: f for f in (
    Family("turning", "turning targets: target yaw rate R_d in [-0.05, 0.05] rad/s, speed U_d "
           "in [0.2, 1] m/s",
           draws=(("reference.R_d", "uniform", [-0.05, 0.05]),
                  ("reference.U_d", "uniform", [0.2, 1.0]))),
    Family("disturbance", "stronger and faster disturbances: k_d in [0, 0.08], omega "
           "log-uniform in [0.01, 0.5] rad/s",
           draws=(("disturbance.k_d", "uniform", [0.0, 0.08]),
                  ("disturbance.omega", "loguniform", [0.01, 0.5]))),
    Family("ts-0.002", "sample time Ts = 0.002 s", fixed=(("simulation.Ts", 0.002),)),
    Family("ts-0.005", "sample time Ts = 0.005 s", fixed=(("simulation.Ts", 0.005),)),
    Family("ts-0.01", "sample time Ts = 0.01 s", fixed=(("simulation.Ts", 0.01),)),
    Family("quantizer", "coarse quantizers: tau_min log-uniform in [0.001, 0.2] per channel",
           draws=(("quantizer.u.tau_min", "loguniform", [0.001, 0.2]),
                  ("quantizer.r.tau_min", "loguniform", [0.001, 0.2]))),
    Family("final-bound", "small final bounds: b_inf log-uniform in [0.005, 0.05] m",
           draws=(("performance.b_inf", "loguniform", [0.005, 0.05]),)),
    Family("horizon-300", "horizon T = 300 s", fixed=(("simulation.T", 300.0),)),
    Family("inertia", "model mismatch: the law's nominal m11, m22, m33 each uniform within "
           "+-30 % of the vessel's", draws=_inertia_draws()),
    Family("supply", "model mismatch: the supply vessel (m23, d23, d32 restored), the law's "
           "diagonal model", fixed=(("vessel.model", "supply"),)),
    Family("far", "far starts: 25-60 m from the target (uniform over the annulus), b0 = 75 m "
           "(R_n(0) <= 0.8; the facing half's 25 m in b0 = 30 m is 0.83)",
           fixed=(("performance.b0", 75.0),), distance=(25.0, 60.0)),
    Family("actuator", "actuator limits: tau_u_max log-uniform in [0.3, 3], tau_r_max "
           "log-uniform in [0.1, 1]",
           draws=(("actuator.tau_u_max", "loguniform", [0.3, 3.0]),
                  ("actuator.tau_r_max", "loguniform", [0.1, 1.0]))),
    Family("noise", "white measurement noise at every sample of the RTK grade's deviations "
           "(docs/sensors.md, in the paper vessel's units), a sensor seed per case",
           draws=(("sensor.seed", "seed", True),), fixed=_NOISE),
    Family("gnss", "the RTK GNSS grade (fixes at 10 Hz, 50 ms late, noise, bias; docs/"
           "sensors.md, in the paper vessel's units) with 5 % of the fixes lost, a sensor "
           "seed per case", draws=(("sensor.seed", "seed", True),),
           fixed=tuple(grade_settings("rtk", "paper")) + (("sensor.dropout", 0.05),)),
)}


def _toml(v: Any) -> str:
    """A TOML value: floats as their repr, strings quoted, lists of either."""
    if isinstance(v, list):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    return repr(float(v)) if isinstance(v, float) else repr(v)


def _set_lines(changes) -> str:
    """``[set]`` lines of ``(dotted path, value)`` changes."""
    return "".join(f'"{k}" = {_toml(v)}\n' for k, v in changes)


def _entries(f: Family) -> list[tuple[str, str, Any]]:
    """The family's random entries after the polar pose: the facing half's uniform draws,
    each replaced by the family's draw of the same field, then the family's new draws."""
    own = {fld: (fld, kind, arg) for fld, kind, arg in f.draws}
    base = [own.pop(fld, (fld, "uniform", [lo, hi])) for fld, lo, hi in _UNIFORM]
    return base + list(own.values())


def stress_text(family: str, cases: int = 200, seed: int = 20261213,
                base: str = "robust-I", sensor: str = "ideal", estimator: str = "none") -> str:
    """The study file of one family of the stress suite, ``cases`` cases (``sensor``,
    ``estimator``: :func:`_sensor_text`; a family that sets its own sensor keeps it, and
    ``kalman`` is told its grade, RTK)."""
    f = FAMILIES[family]
    pi = repr(math.pi)
    h = repr(math.pi / 3)
    lo, hi = f.distance
    fixed = _set_lines(f.fixed)
    own = any(k.startswith("sensor.") for k, _ in f.fixed)
    if own:  # the family's own sensor (of the RTK grade); the estimator told that grade
        extra_vary = ""
        extra = _set_lines(kalman_settings("rtk", "paper")) if estimator == "kalman" else ""
    else:
        extra, extra_vary = _sensor_text(sensor, estimator)
    fixed += extra
    fixed = f"\n[set]\n{fixed}" if fixed else ""
    polar = (f"polar = {{ distance = [{lo!r}, {hi!r}], bearing = [-{pi}, {pi}], "
             f"heading = [-{h}, {h}], area = true }}")
    vary = "".join(f'\n[[vary]]\nfield = "{fld}"\n{kind} = {_toml(arg)}\n'
                   for fld, kind, arg in _entries(f))
    head = textwrap.fill(
        f'Stress study, family "{family}": {cases} cases, the facing half of the Monte Carlo '
        "(within 25 m, roughly facing the target, random body velocities, disturbance "
        f"amplitude and quantizer settings) with {f.what}.", 97, initial_indent="# ",
        subsequent_indent="# ", break_on_hyphens=False)
    return f"""{head}
#   usvtrack sweep THIS.toml --out DIR     then     usvtrack sweep report DIR
# (usvtrack montecarlo --suite stress runs every family.) Change `base` for another law.

[study]
name = "stress-{family}"
base = "{base}"
seed = {seed}
replicates = {cases}
{fixed}
[[vary]]
{polar}
{vary}{extra_vary}"""


def suite_studies(suite: str, cases: int | None = None, seed: int = 20261213,
                  base: str = "paper-I", sensor: str = "ideal", estimator: str = "none",
                  families: list[str] | None = None) -> dict[str, Study]:
    """The studies of a suite by label (half or family); ``cases`` in all for ``default``, per
    family for ``stress`` (None: the suite's default, :data:`SUITES`); ``sensor`` a navigation
    grade (:data:`usvtrack.models.grades.GRADES`, or ``ideal``) and ``estimator`` ``none`` or
    ``kalman`` for every study (a family that sets the sensor keeps its own); ``families``:
    only these studies (None: all)."""
    if suite not in SUITES:
        raise ConfigError("--suite", suite, f"must be one of {', '.join(SUITES)}")
    if sensor != "ideal" and sensor not in GRADES:
        raise ConfigError("--sensor", sensor, f"must be one of ideal, {', '.join(GRADES)}")
    if estimator not in ("none", "kalman"):
        raise ConfigError("--estimator", estimator, "must be one of none, kalman")
    n = SUITES[suite] if cases is None else cases
    labels = list(HALVES if suite == "default" else FAMILIES)
    for f in families or ():
        if f not in labels:
            raise ConfigError("families", f, f"must be some of {', '.join(labels)}")
    labels = [f for f in labels if families is None or f in families]
    if suite == "default":
        return {h: loads_study(study_text(h, n, seed, base, sensor, estimator)) for h in labels}
    return {f: loads_study(stress_text(f, n, seed, base, sensor, estimator)) for f in labels}


# ----------------------------------------------------------------------------------------------
# running a suite
# ----------------------------------------------------------------------------------------------
def _quantiles(x: np.ndarray) -> str:
    x = x[np.isfinite(x)]
    if not x.size:
        return "— | — | — | — | —"
    q = np.percentile(x, [0, 5, 50, 95, 100])
    return " | ".join(f"{v:.4g}" for v in q)


def run_montecarlo(out: str | Path, *, suite: str = "default", cases: int | None = None,
                   seed: int = 20261213, base: str = "paper-I", workers: int | None = None,
                   dask: str | None = None, dask_timeout: float = 10.0, progress: bool = True,
                   echo=print, families: list[str] | None = None,
                   reports: bool = True, sensor: str = "ideal",
                   estimator: str = "none") -> dict[str, int]:
    """Run the studies of ``suite`` into ``out/<half or family>`` and write ``out/montecarlo.md``,
    the status tables (``out/tables/``, CSV and LaTeX), the failures as ready-to-run scenario
    files in ``out/failures/`` and each study's report and histograms. The tables and the
    failures appear whole or not at all; each study's store is resumed by the same call.

    Parameters
    ----------
    out : path
        Output directory (created).
    suite : str
        ``"default"`` (the two halves of the robustness study, ``cases`` in all) or
        ``"stress"`` (one study per family of :data:`FAMILIES`, ``cases`` each).
    cases : int, optional
        At least 2 (None: :data:`SUITES`).
    seed, base, workers, dask, dask_timeout, progress
        As for :func:`~usvtrack.studies.sweep.run_study`; ``base`` a preset.
    families : list of str, optional
        Only these studies of the suite (None: all of them), e.g. to test or to rerun one.
    reports : bool
        Write each study's ``report.md`` and figures (about 5 s a study).
    sensor, estimator : str
        What the law sees in every study (:func:`suite_studies`): a navigation grade and
        ``none`` or ``kalman``.

    Returns
    -------
    dict
        Cases by status over the whole suite.
    """
    if base not in PRESETS:
        raise ConfigError("--base", base, f"must be one of {', '.join(PRESETS)}")
    if suite not in SUITES:
        raise ConfigError("--suite", suite, f"must be one of {', '.join(SUITES)}")
    n = SUITES[suite] if cases is None else cases
    if n < 2:
        raise ConfigError("--cases", n, "must be an integer >= 2")
    studies = suite_studies(suite, n, seed, base, sensor, estimator, families)  # valid first
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    frames = {}
    for label, study in studies.items():
        frames[label] = _run_one_study(study, out / label, workers, dask, dask_timeout,
                                       progress, echo, label, reports)
    with atomic_dir(out / "failures", overwrite=True) as fail_dir, \
            atomic_dir(out / "tables", overwrite=True) as tables, \
            atomic_file(out / "montecarlo.md") as md:
        _write_failures(studies, frames, fail_dir)
        text = (_default_text(frames, n, seed, base) if suite == "default"
                else _stress_text(studies, frames, n, seed, base))
        md.write_text(text, encoding="utf-8")
        _write_tables(suite, studies, frames, tables, n, seed, base)
    return _totals(frames)


def _run_one_study(study: Study, d: Path, workers, dask, dask_timeout: float, progress: bool,
                   echo, label: str, reports: bool = True):
    """Run (or resume) one study, write its report; returns its cases as a frame."""
    from .sweep import open_store, report, run_study

    run_study(study, d, workers=workers, dask=dask, dask_timeout=dask_timeout,
              progress=progress, force_new=True)
    if reports:
        report(d)
    with open_store(d) as store:
        df = store.frame()
    counts = df["status"].value_counts().to_dict()
    echo(f"{label}: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    return df


def _totals(frames: dict[str, Any]) -> dict[str, int]:
    totals: dict[str, int] = {}
    for df in frames.values():
        for k, v in df["status"].value_counts().items():
            totals[k] = totals.get(k, 0) + int(v)
    return totals


def _write_failures(studies: dict[str, Study], frames: dict[str, Any], fail_dir: Path) -> None:
    """Every case that did not end ``ok`` as a scenario file ``<label>-<case>.toml``."""
    for label, df in frames.items():
        study = studies[label]
        for cid in df[df["status"] != "ok"]["case_id"]:
            cfg = study.case(study.case_index(cid))[0]
            name = f"{label}-{cid}"
            (fail_dir / f"{name}.toml").write_text(dumps(cfg.replace(name=name)),
                                                   encoding="utf-8")


def _section(label: str, df) -> list[str]:
    """One study's part of ``montecarlo.md``: statuses, warnings, metric quantiles."""
    from .sweep import warning_counts

    counts = df["status"].value_counts().to_dict()
    warned = warning_counts(df)
    L = ["| status | cases |", "|---|---|",
         *[f"| {k} | {v} |" for k, v in sorted(counts.items())], "",
         "Warnings: " + (", ".join(f"{k} {len(v)} ({', '.join(v[:3])}…)"
                                   for k, v in warned.items()) or "none") + ".", "",
         "| metric | min | p5 | median | p95 | max |", "|---|---|---|---|---|---|"]
    for m in ("max_R_n", "rms_R_e_last_50s", "transmissions_per_s_u", "transmissions_per_s_r"):
        L.append(f"| {m} | {_quantiles(np.asarray(df[m], dtype=float))} |")
    return L + ["", f"Histograms and scatter plots: [{label}/report.md]({label}/report.md).", ""]


def _ending(totals: dict[str, int]) -> list[str]:
    n_bad = sum(v for k, v in totals.items() if k != "ok")
    return ["## All cases", "", "| status | cases |", "|---|---|",
            *[f"| {k} | {v} |" for k, v in sorted(totals.items())], "",
            (f"{n_bad} failures, each as a ready-to-run scenario in `failures/` "
             "(`usvtrack run failures/NAME.toml --out DIR`)." if n_bad else
             "No failures: every case kept the bound with status ok."),
            "", "The status table as CSV and booktabs LaTeX: `tables/status.csv|tex`."]


def _default_text(frames: dict[str, Any], cases: int, seed: int, base: str) -> str:
    L = [f"# Monte Carlo, {cases} cases, base {base}, seed {seed}", "",
         "Steady-state RMS of R_e is over the last 50 s of the 200 s horizon; transmissions per "
         "second of each channel (an unquantized link sends 1000).", ""]
    for half, df in frames.items():
        L += [f"## {half} ({len(df)} cases)", "", *_section(half, df)]
    return "\n".join(L + _ending(_totals(frames))) + "\n"


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion ``k/n`` (95 % for z = 1.96)."""
    if n <= 0:
        return 0.0, 1.0
    p = k / n
    den = 1.0 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return max(0.0, mid - half), min(1.0, mid + half)


def family_rows(frames: dict[str, Any], studies: dict[str, Study]) -> list[dict[str, Any]]:
    """One row per study: cases by status, the failure rate's 95 % interval, chattering
    warnings, max R_n, median transmissions/s, its horizon and Ts."""
    from .sweep import warning_counts

    rows = []
    for label, df in frames.items():
        counts = df["status"].value_counts().to_dict()
        n = len(df)
        bad = n - int(counts.get("ok", 0))
        lo, hi = wilson(bad, n)
        rn = np.asarray(df["max_R_n"], dtype=float)
        sim = studies[label].base.simulation
        row = {"family": label, "cases": n, **{s: int(counts.get(s, 0)) for s in STATUSES},
               "not_ok": bad, "not_ok_lo": lo, "not_ok_hi": hi,
               "chattering": len(warning_counts(df).get("chattering", [])),
               "max_R_n": float(np.nanmax(rn)) if np.isfinite(rn).any() else math.nan,
               "T": sim.T, "Ts": sim.Ts}
        for c in ("u", "r"):
            x = np.asarray(df[f"transmissions_per_s_{c}"], dtype=float)
            x = x[np.isfinite(x)]
            row[f"median_tx_{c}"] = float(np.median(x)) if x.size else math.nan
        rows.append(row)
    return rows


def _pct(lo: float, hi: float) -> str:
    return f"{100 * lo:.1f}–{100 * hi:.1f} %"


def _matrix(rows: list[dict[str, Any]]) -> list[str]:
    """The families as one Markdown table."""
    L = ["| family | T [s] | Ts [s] | cases | " + " | ".join(STATUSES)
         + " | not ok, 95 % CI | chattering | max R_n | median tx/s τ_u / τ_r |",
         "|---" * (len(STATUSES) + 8) + "|"]
    for r in rows:
        L.append(f"| {r['family']} | {r['T']:g} | {r['Ts']:g} | {r['cases']} | "
                 + " | ".join(str(r[s]) for s in STATUSES)
                 + f" | {_pct(r['not_ok_lo'], r['not_ok_hi'])} | {r['chattering']} | "
                 f"{r['max_R_n']:.3g} | {r['median_tx_u']:.3g} / {r['median_tx_r']:.3g} |")
    return L


def _stress_text(studies: dict[str, Study], frames: dict[str, Any], cases: int, seed: int,
                 base: str) -> str:
    L = [f"# Stress study, {cases} cases per family, base {base}, seed {seed}", "",
         "Each family is the facing half of the Monte Carlo (within 25 m, roughly facing the "
         "target, random ν(0), k_d ∈ [0, 0.05], δ ∈ [0.005, 0.2], τ_min ∈ [0.001, 0.02]) with "
         "one condition changed; case k of every family starts from the same random numbers. "
         "Steady-state RMS of R_e is over the last 50 s of the family's horizon; transmissions "
         "per second of each channel (an unquantized link sends 1/Ts).", ""]
    for label, df in frames.items():
        L += [f"## {label} ({len(df)} cases)", "", FAMILIES[label].what[0].upper()
              + FAMILIES[label].what[1:] + ".", "", *_section(label, df)]
    L += ["## All families", "", *_matrix(family_rows(frames, studies)), "",
          "Not ok: every status but `ok`, with its Wilson 95 % interval; chattering: cases with "
          "the warning (docs/metrics.md). As CSV and LaTeX: `tables/families.csv|tex`.", ""]
    return "\n".join(L + _ending(_totals(frames))) + "\n"


def _write_tables(suite: str, studies: dict[str, Study], frames: dict[str, Any], tables: Path,
                  cases: int, seed: int, base: str) -> None:
    key = "half" if suite == "default" else "family"
    rows = [{key: label, "status": k, "cases": int(v)} for label, df in frames.items()
            for k, v in df["status"].value_counts().items()]
    what = "Monte Carlo" if suite == "default" else "Stress study"
    each = "" if suite == "default" else " per family"
    write_table(rows, (key, "status", "cases"), tables / "status",
                caption=f"{what}, {cases} cases{each}, base {base}, seed {seed}")
    if suite == "stress":
        cols = ("family", "T", "Ts", "cases", *STATUSES, "not_ok", "not_ok_lo", "not_ok_hi",
                "chattering", "max_R_n", "median_tx_u", "median_tx_r")
        write_table(family_rows(frames, studies), cols, tables / "families",
                    caption=f"{what}, {cases} cases{each}, base {base}, seed {seed}")


# ----------------------------------------------------------------------------------------------
# both laws side by side (docs/robust.md)
# ----------------------------------------------------------------------------------------------
#: how :func:`lost_verdicts` decides a case a law lost, in the order of its table cell
VERDICTS = ("run", "feasible", "infeasible", "undecided", "not decided")


def _opened(dirs: dict[str, str | Path], families: tuple[str, ...]) -> dict[str, dict]:
    """Per law of ``dirs`` and family, the store's ``(frame, study)``."""
    from .sweep import open_store

    out: dict[str, dict] = {}
    for law, d in dirs.items():
        out[law] = {}
        for f in families:
            with open_store(Path(d) / f) as store:
                out[law][f] = store.frame(), store.study
    return out


def lost_verdicts(dirs: dict[str, str | Path], families: tuple[str, ...],
                  opened: dict[str, dict] | None = None) -> dict[tuple[str, str], dict[str, int]]:
    """Per ``(law, family)``, the cases the law did not keep (not ``ok`` with max R_n < 1)
    counted by what is known of their bound (:data:`VERDICTS`):

    * ``run`` — some law's run of a case with the same feasibility question (the same
      :func:`usvtrack.studies.feasibility.verdict_key`: the scenario without its law, sensor
      and estimator; any family, any law in ``dirs``) kept it: the commands it sent are a
      witness (the decided scenario runs them through the same chain);
    * ``feasible`` / ``infeasible`` / ``undecided`` — the feasibility oracle's verdict, where one
      was computed for this code version (``benchmarks/stress_feasibility.py``; none is
      computed here);
    * ``not decided`` — neither.

    ``opened``: the stores as :func:`_opened` reads them, if the caller has them."""
    from .feasibility import cache_path, verdict_at

    witnessed: set[Path] = set()
    lost: dict[tuple[str, str], list[Path]] = {}
    for law, per_family in (opened or _opened(dirs, families)).items():
        for f, (df, study) in per_family.items():
            keys = lost.setdefault((law, f), [])
            for k, status, rn in zip(df["idx"], df["status"], df["max_R_n"], strict=True):
                key = cache_path(study.case(int(k))[0])  # named by the verdict's key
                if status == "ok" and rn < 1.0:
                    witnessed.add(key)
                else:
                    keys.append(key)
    out = {}
    for cell, keys in lost.items():
        counts = dict.fromkeys(VERDICTS, 0)
        for key in keys:
            if key in witnessed:
                counts["run"] += 1
                continue
            doc = verdict_at(key)
            counts["not decided" if doc is None else doc["verdict"]] += 1
        out[cell] = counts
    return out


def compare_table(dirs: dict[str, str | Path], families: tuple[str, ...] | None = None) -> str:
    """The stress table of ``docs/robust.md``: per family (``families``, default all), one row
    per law (``dirs`` maps a law to the ``--out`` of its ``usvtrack montecarlo --suite stress``
    run) with the cases by status, the Wilson 95 % interval of the share not ``ok``, the cases
    with a ``chattering`` warning, the median transmissions per second, the largest R_n of
    any case and what is known of the bounds it lost (:func:`lost_verdicts`)."""
    families = tuple(FAMILIES) if families is None else families
    opened = _opened(dirs, families)
    per_law = {}
    for law, per_family in opened.items():
        frames = {f: df for f, (df, _) in per_family.items()}
        studies = {f: st for f, (_, st) in per_family.items()}
        per_law[law] = {r["family"]: r for r in family_rows(frames, studies)}
    verdicts = lost_verdicts(dirs, families, opened)
    L = ["| family | T [s] | Ts [s] | law | cases | ok | pp_violated | saturated | diverged "
         "| singular | not ok, 95 % CI | chattering | median tx/s τ_u / τ_r | max R_n "
         "| lost, feasible by a run / by the oracle / infeasible / undecided / not decided |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for f in families:
        for law, rows in per_law.items():
            r = rows[f]
            extra = f" (+{r['error']} error)" if r["error"] else ""
            v = verdicts[(law, f)]
            L.append(f"| {f} | {r['T']:g} | {r['Ts']:g} | {law} | {r['cases']} | {r['ok']} | "
                     f"{r['pp_violated']} | {r['saturated']} | {r['diverged']} | "
                     f"{r['singular']}{extra} | {_pct(r['not_ok_lo'], r['not_ok_hi'])} | "
                     f"{r['chattering']} | {r['median_tx_u']:.3g} / {r['median_tx_r']:.3g} | "
                     f"{r['max_R_n']:.3g} | {sum(v.values())}: "
                     + " / ".join(str(v[x]) for x in VERDICTS) + " |")
    return "\n".join(L) + "\n"
