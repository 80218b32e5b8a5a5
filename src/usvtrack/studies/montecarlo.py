"""The robustness Monte Carlo: two ready studies and ``usvtrack montecarlo``.

Half the cases start anywhere within 25 m of the target (uniform over the disc) roughly facing it
(|ψ_e(0)| ≤ π/3); half within 10 m with any heading. Every case draws ν(0) with |u|, |v| ≤ 0.5
and |r| ≤ 0.2, k_d ∈ [0, 0.05], and for each channel δ ∈ [0.005, 0.2], τ_min ∈ [0.001, 0.02].
``examples/montecarlo-facing.toml`` and ``examples/montecarlo-any-heading.toml`` are this module's
:func:`study_text` for 1,000 cases (a test keeps them identical).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..config import PRESETS, dumps
from ..core.files import atomic_dir, atomic_file
from ..core.params import ConfigError
from ..outputs.tables import write_table
from .study import loads_study

__all__ = ["HALVES", "study_text", "run_montecarlo"]

HALVES = {
    "facing": dict(distance=25.0, heading=math.pi / 3, seed_offset=0,
                   what="anywhere within 25 m of the target (uniform over the disc), roughly "
                   "facing it\n# (|psi_e(0)| <= pi/3)"),
    "any-heading": dict(distance=10.0, heading=math.pi, seed_offset=1,
                        what="anywhere within 10 m of the target (uniform over the disc), with "
                        "any heading"),
}


#: the draws every case makes besides its position: (field, low, high), uniform
_UNIFORM = (("initial.u", -0.5, 0.5), ("initial.v", -0.5, 0.5), ("initial.r", -0.2, 0.2),
            ("disturbance.k_d", 0.0, 0.05),
            ("quantizer.u.delta", 0.005, 0.2), ("quantizer.u.tau_min", 0.001, 0.02),
            ("quantizer.r.delta", 0.005, 0.2), ("quantizer.r.tau_min", 0.001, 0.02))


def study_text(half: str, cases: int = 1000, seed: int = 20261213, base: str = "paper-I") -> str:
    """The study file of one half of a Monte Carlo of ``cases`` cases in all."""
    h = HALVES[half]
    n = cases // 2 if half == "facing" else cases - cases // 2
    pi = repr(math.pi)
    uniform = "".join(f'\n[[vary]]\nfield = "{f}"\nuniform = [{lo!r}, {hi!r}]\n'
                      for f, lo, hi in _UNIFORM)
    polar = (f"polar = {{ distance = [0.5, {h['distance']!r}], bearing = [-{pi}, {pi}], "
             f"heading = [-{h['heading']!r}, {h['heading']!r}], area = true }}")
    return f"""# Monte Carlo of the robustness study, half "{half}": {n} cases with the vessel
# {h['what']}; random body velocities, disturbance amplitude and quantizer settings.
#   usvtrack sweep THIS.toml --out DIR     then     usvtrack sweep report DIR
# (usvtrack montecarlo runs both halves.) Change `base` to run it for another scenario.

[study]
name = "mc-{half}"
base = "{base}"
seed = {seed + h['seed_offset']}
replicates = {n}

[[vary]]
{polar}
{uniform}"""


def _quantiles(x: np.ndarray) -> str:
    x = x[np.isfinite(x)]
    if not x.size:
        return "— | — | — | — | —"
    q = np.percentile(x, [0, 5, 50, 95, 100])
    return " | ".join(f"{v:.4g}" for v in q)


def run_montecarlo(out: str | Path, *, cases: int = 1000, seed: int = 20261213,
                   base: str = "paper-I", workers: int | None = None, dask: str | None = None,
                   dask_timeout: float = 10.0, progress: bool = True,
                   echo=print) -> dict[str, Any]:
    """Run both halves into ``out/<half>`` and write ``out/montecarlo.md``, the failures as
    ready-to-run scenario files in ``out/failures/`` and each half's report and histograms.
    The table and the failures appear whole or not at all."""
    if base not in PRESETS:
        raise ConfigError("--base", base, f"must be one of {', '.join(PRESETS)}")
    if cases < 2:
        raise ConfigError("--cases", cases, "must be an integer >= 2")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with atomic_dir(out / "failures", overwrite=True) as fail_dir, \
            atomic_dir(out / "tables", overwrite=True) as tables, \
            atomic_file(out / "montecarlo.md") as md:
        totals, text, rows = _halves(out, fail_dir, cases, seed, base, workers, dask,
                                     dask_timeout, progress, echo)
        md.write_text(text, encoding="utf-8")
        write_table(rows, ("half", "status", "cases"), tables / "status",
                    caption=f"Monte Carlo, {cases} cases, base {base}, seed {seed}")
    return totals


def _halves(out: Path, fail_dir: Path, cases: int, seed: int, base: str, workers, dask,
            dask_timeout: float, progress: bool, echo) -> tuple[dict[str, int], str, list]:
    from .sweep import open_store, report, run_study, warning_counts

    L = [f"# Monte Carlo, {cases} cases, base {base}, seed {seed}", "",
         "Steady-state RMS of R_e is over the last 50 s of the 200 s horizon; transmissions per "
         "second of each channel (an unquantized link sends 1000).", ""]
    totals: dict[str, int] = {}
    rows: list[dict[str, Any]] = []
    for half in HALVES:
        text = study_text(half, cases, seed, base)
        study = loads_study(text)
        d = out / half
        run_study(study, d, workers=workers, dask=dask, dask_timeout=dask_timeout,
                  progress=progress, force_new=True)
        report(d)
        with open_store(d) as store:
            df = store.frame()
        counts = df["status"].value_counts().to_dict()
        for k, v in counts.items():
            totals[k] = totals.get(k, 0) + int(v)
            rows.append({"half": half, "status": k, "cases": int(v)})
        warned = warning_counts(df)
        L += [f"## {half} ({len(df)} cases)", "",
              "| status | cases |", "|---|---|",
              *[f"| {k} | {v} |" for k, v in sorted(counts.items())], "",
              "Warnings: " + (", ".join(f"{k} {len(v)} ({', '.join(v[:3])}…)"
                                        for k, v in warned.items()) or "none") + ".", "",
              "| metric | min | p5 | median | p95 | max |", "|---|---|---|---|---|---|"]
        for m in ("max_R_n", "rms_R_e_last_50s", "transmissions_per_s_u",
                  "transmissions_per_s_r"):
            L.append(f"| {m} | {_quantiles(np.asarray(df[m], dtype=float))} |")
        L += ["", f"Histograms and scatter plots: [{half}/report.md]({half}/report.md).", ""]
        bad = df[df["status"] != "ok"]
        for cid in bad["case_id"]:
            cfg = study.case(study.case_index(cid))[0]
            name = f"{half}-{cid}"
            (fail_dir / f"{name}.toml").write_text(dumps(cfg.replace(name=name)),
                                                   encoding="utf-8")
        echo(f"{half}: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    n_bad = sum(v for k, v in totals.items() if k != "ok")
    L += ["## All cases", "", "| status | cases |", "|---|---|",
          *[f"| {k} | {v} |" for k, v in sorted(totals.items())], "",
          (f"{n_bad} failures, each as a ready-to-run scenario in `failures/` "
           "(`usvtrack run failures/NAME.toml --out DIR`)." if n_bad else
           "No failures: every case kept the bound with status ok.")]
    L += ["", "The status table as CSV and booktabs LaTeX: `tables/status.csv|tex`."]
    return totals, "\n".join(L) + "\n", rows
