"""``usvtrack paper``: the paper's four scenarios, with the HLQ and without quantization, and an
honest report of what reproduces."""

from __future__ import annotations

import json
import math
import os
import sys
import time
from concurrent.futures import Future, as_completed
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any

from ..core.params import ConfigError
from ..core.processes import ProcessStream, WorkerError, process_pool, stop_pool
from ..sim.metrics import rms_label, shown_status
from . import figdata
from .paper_runs import SCENARIOS, VARIANTS, RunRecord, simulations

__all__ = ["run_paper", "RunRecord", "SCENARIOS", "VARIANTS"]


def _draw(views: list, out: Path, stem: str, prefix: str) -> dict[str, float]:
    """In a drawing process: draw one figure on the process's kept figures (see
    :func:`usvtrack.outputs.plots.save_views`)."""
    from . import plots

    t0 = time.process_time()
    plots.save_views(views, out, [stem], prefix=prefix, keep=True)
    return {"figures": time.process_time() - t0}


def _one_line(exc: Exception, what: str) -> ConfigError:
    """A worker's failure as one line (a ConfigError naming the task)."""
    if isinstance(exc, ConfigError):
        return exc
    if isinstance(exc, BrokenProcessPool):  # which task's process it was is not known
        return ConfigError("paper", "figures", "a drawing process died (killed, or out of "
                           "memory?)")
    if isinstance(exc, WorkerError):
        return ConfigError("paper", what, f"the simulation process failed: {exc}")
    return ConfigError("paper", what, f"its worker failed: {type(exc).__name__}: {exc}")


class _Paper:
    """One ``usvtrack paper``. A child process simulates the runs one after the other (the
    compiled kernels and the CSV writer load once there) and writes their files, streaming
    each run's record and view here as its simulation ends
    (:func:`usvtrack.outputs.paper_runs.simulations`). It starts first, before this process
    imports matplotlib, and imports the numerics itself meanwhile: each process loads only
    what it needs, on its own core. This process then draws each layout once
    (:func:`usvtrack.outputs.plots.warm_up`) and starts the drawing processes, which inherit
    those figures; each figure of a run becomes a task for whichever is free, the overlays of
    a variant once its four runs have ended. Neither this process nor the drawing processes
    import numba: records and views hold numbers, strings and arrays only."""

    def __init__(self, out: Path, log_every: int, csv_every: int, figures: bool,
                 workers: int, format: str | None, style: str | None) -> None:
        self.out, self.figures, self.workers = out, figures, workers
        self.format, self.style = format, style
        dpi, scale = _figure_settings(style)
        self.sims = ProcessStream(simulations, out, log_every, csv_every, figures, dpi, scale)
        self.draws = None
        self.plots: Any = None
        self.views: dict[str, dict[str, Any]] = {q: {} for q in VARIANTS}
        self.tasks: dict[Future, str] = {}  # figures: what each task draws
        #: CPU seconds by step, summed over the processes
        self.times: dict[str, float] = dict.fromkeys(("simulation", "CSV", "figures"), 0.0)

    def _add(self, times: dict[str, float]) -> None:
        for k, x in times.items():
            self.times[k] += x

    def run(self, echo) -> tuple[dict[str, RunRecord], dict[str, RunRecord]]:
        """The runs and diagnostic variants, each echoed as it ends; then the figures."""
        self.sims.start()
        if self.figures:
            t0 = time.process_time()
            from . import plots  # matplotlib: while the simulation process starts

            self.plots = plots
            if self.format is not None or self.style is not None:
                plots.figure_options(self.format or plots.ext(),  # the other one as it is
                                     self.style or plots._OPTIONS["style"])
            plots.warm_up()
            self.times["figures"] += time.process_time() - t0
            self.draws = process_pool(self.workers, plots.warm_up)
        runs, diagnostics = {}, {}
        try:
            for kind, record, v, times in self.sims:
                self._add(times)
                if kind == "run":
                    runs[record.name] = record
                    s = record.summary
                    echo(f"{record.name:<16} {shown_status(s):<12} t_end={s['t_end']:8.3f} "
                         f"s  max R_n={s['max_R_n']:.4f}")
                    if v is not None:
                        self._figures(v, record.quantizer)
                elif kind == "diagnostic":
                    diagnostics[record.name] = record
                    echo(f"{record.name:<28} {record.status:<12} "
                         f"t_end={record.summary['t_end']:8.3f} s  (diagnostic)")
        except (WorkerError, BrokenProcessPool) as exc:  # the latter from submit
            raise _one_line(exc, "simulations") from None
        for f in as_completed(self.tasks):
            try:
                self._add(f.result())
            except Exception as exc:
                raise _one_line(exc, self.tasks[f]) from None
        return runs, diagnostics

    def _figures(self, v: Any, q: str) -> None:
        name = v.name
        for stem in self.plots.stems_for([v]):
            self._draw([v], self.out / name, stem, "", f"{name}/{stem}")
        self.views[q][name] = v
        if len(self.views[q]) == len(SCENARIOS):
            views = list(self.views[q].values())  # in the order of SCENARIOS
            prefix = "" if q == VARIANTS[0] else f"{q}_"
            for stem in self.plots.stems_for(views, overlay=True):
                self._draw(views, self.out / "figures", stem, prefix, f"figures/{prefix}{stem}")

    def _draw(self, views: list, out: Path, stem: str, prefix: str, what: str) -> None:
        views = [self.plots.for_figure(v, stem) for v in views]
        self.tasks[self.draws.submit(_draw, views, out, stem, prefix)] = what

    def stop(self) -> None:
        """End every process now (Ctrl-C, SIGTERM): nothing is written after this returns."""
        self.sims.stop()
        if self.draws is not None:
            stop_pool(self.draws)

    def close(self) -> None:
        if self.draws is not None:
            self.draws.shutdown()
        if self.plots is not None:
            self.plots.release_kept()  # the warmed figures were for the drawing processes


def _figure_settings(style: str | None) -> tuple[float, float]:
    """Resolution and scale of the figures to be written: those of
    :mod:`usvtrack.outputs.plots` if it is loaded and no style is given (a caller may have set
    them), else the defaults of ``style``, known without loading matplotlib."""
    plots = sys.modules.get("usvtrack.outputs.plots")
    if plots is not None and style is None:
        return plots._save_dpi(), plots._OPTIONS["scale"]
    return (figdata.SAVE_DPI if plots is None else plots._save_dpi(),
            figdata.SCALES[style or "default"])


def run_paper(out: str | Path, *, log_every: int = 1, csv_every: int = 10,
              figures: bool = True, workers: int | None = None, format: str | None = None,
              style: str | None = None, echo=print) -> dict[str, RunRecord]:
    """Run the four scenarios with the HLQ and without quantization, write every run's outputs
    under ``out`` and the report ``out/report.md``.

    One process simulates; ``workers`` processes draw the figures in parallel from the views of
    the runs (:func:`usvtrack.outputs.figdata.view`), each figure once (see :class:`_Paper`).
    The last line echoed is the split of the time: CPU seconds of simulation (with the metrics
    the report needs), CSV (the record files) and figures (views and drawing), summed over the
    processes; the report; the wall time.

    Parameters
    ----------
    out : path
        Output directory.
    log_every : int
        Record every N-th sample in memory (metrics always use every sample).
    csv_every : int
        Keep every N-th recorded row in each ``timeseries.csv``.
    figures : bool
        Write the PNG figures.
    workers : int, optional
        Drawing processes (default: the number of CPUs, at most 8). Results do not depend on
        it.
    format, style : str, optional
        The figures' format and style (:func:`usvtrack.outputs.plots.figure_options`), set
        for this and later figures; default: as they are.
    """
    if style is not None and style not in figdata.SCALES:
        raise ConfigError("--style", style, f"must be one of {', '.join(figdata.SCALES)}")
    t0 = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    workers = workers or min(8, os.cpu_count() or 1)
    paper = _Paper(out, log_every, csv_every, figures, workers, format, style)
    try:
        runs, diagnostics = paper.run(echo)
    except BaseException:
        paper.stop()
        raise
    finally:
        paper.close()
    t1 = time.perf_counter()
    (out / "summaries.json").write_text(json.dumps(
        {n: {"summary": r.summary, "mechanism": r.mechanism}
         for n, r in {**runs, **diagnostics}.items()}, indent=2) + "\n", encoding="utf-8")
    e = paper.plots.ext() if paper.plots is not None else (format or "png")
    (out / "report.md").write_text(render_report(runs, figures, csv_every, diagnostics, e),
                                   encoding="utf-8")
    t2 = time.perf_counter()
    echo(f"report: {out / 'report.md'}")
    echo("time: " + ", ".join(f"{k} {x:.2f} s" for k, x in paper.times.items())
         + f" (CPU; figures drawn by {workers if figures else 0} processes); "
         f"report {t2 - t1:.2f} s; {t2 - t0:.2f} s in all")
    return runs


def _f(x: Any, fmt: str = ".4g") -> str:
    return "—" if x is None else format(x, fmt)


def _row(r: RunRecord) -> str:
    s = r.summary
    link = s["unquantized_per_s"]
    red_u = "—" if not s["transmissions_per_s_u"] else f"{link / s['transmissions_per_s_u']:.0f}x"
    red_r = "—" if not s["transmissions_per_s_r"] else f"{link / s['transmissions_per_s_r']:.0f}x"
    return (f"| {s['quantizer_u']} | **{shown_status(s)}** | {s['t_end']:.3f} | "
            f"{s['max_R_n']:.4f} | {_f(s['rms_R_e_last_50s'])} | "
            f"{_f(s['transmissions_per_s_u'], '.1f')} | {_f(s['transmissions_per_s_r'], '.1f')} | "
            f"{link:.0f} | {red_u} / {red_r} |")


def _mechanism_text(name: str, m: dict[str, Any]) -> str:
    over = (f"the target passed from ahead of the vessel to behind it (overtaking) at "
            f"t = {m['t_overtake']:.3f} s; " if m["t_overtake"] is not None else "")
    return (
        f"- **{name}**: closest approach R_e = {m['R_e_min']:.3g} m at t = {m['t_R_e_min']:.3f} s; "
        f"{over}in the last second the line of sight psi_r swung by "
        f"{_f(m['psi_r_swing_last_1s'], '.3f')} rad, |psi_r_dot| peaked at "
        f"{m['max_abs_psi_r_dot']:.4g} rad/s, |psi_e| reached "
        f"{_f(m['max_abs_psi_e_last_1s'], '.3f')}"
        f" rad and |r| {_f(m['max_abs_r_last_1s'], '.4g')} rad/s. At closest approach "
        f"lambda1_hat = {m['lambda1_hat_at_R_e_min']:.4g} (started at {m['lambda1_hat_0']:g}); "
        f"in the 10 s before it the quantized surge force was zero in "
        f"{100 * (m['frac_Q_tau_u_zero_10s_before'] or 0):.0f} % of the samples "
        f"(u = {m['u_at_R_e_min']:.3f} m/s, v = {m['v_at_R_e_min']:.3f} m/s). Mean u_e over the "
        f"5 s before closest approach: {m['mean_u_e_5s_before']:+.4f} m/s; the surge force "
        "needed to hold speed first turned negative at t = "
        f"{_f(m['t_required_thrust_negative'], '.2f')} s.")


_LOS_MECHANISM = [
    "The mechanism, read off these numbers:", "",
    "1. **The law regulates R_e to zero and has no lower barrier.** With u_c = alpha_u, (19) and "
    "(22) give exactly `R_t' = Gamma_R (-k1 R_t + u_e cos psi_e)` (23), up to the filter lag "
    "u_c - alpha_u: R_t can only rest at `u_e cos psi_e / k1`. The funnel "
    "(17) only bounds R_e from above; nothing keeps it above 0.",
    "2. **A steady surge force needs a steady u_e of the same sign.** The surge law (31)-(33) is "
    "proportional in u_e (no integral action): `tau_u ≈ m11 lambda1_hat (k2 + k_u) u_e`. In "
    "Scenarios I and III the force needed to hold speed, `m11 f_u(u) - tau_wu - m22 v r`, stays "
    "positive, so u_e > 0 and R_t rests at u_e/k1 > 0 (with k1 = 0.01 that is R_e ≈ 8 mm). With "
    "k_d = 0.04 (II and IV) the surge disturbance tau_wu = k_d sin(0.01 t) and the sway coupling "
    "push harder than damping holds back; the needed force turns negative (braking), u_e < 0, "
    "R_t has no admissible equilibrium, and R_e is driven to zero at a rate ≈ |u_e|: the vessel "
    "runs onto the virtual target and past it.",
    "3. **The line of sight is singular at the target.** psi_r = atan2(y_e, x_e) (11) is undefined "
    "at R_e = 0 and `psi_r_dot = (x_e y_e' - y_e x_e')/R_e²` grows like 1/R_e. As the vessel "
    "passes the target, psi_r swings by about pi within a fraction of a second, psi_r_dot "
    "reaches hundreds of rad/s, and (45) `alpha_r = k3 psi_e + psi_r_dot` passes the spike "
    "through the filter (47) into the yaw command (54)-(55); psi_e approaches pi/2, where (22) "
    "divides by cos(psi_e). The yaw rate runs away and the run diverges.",
    "4. **The leakage of (36) hastens it but is not necessary.** `lambda1_hat' = c5 (u_e tau_u* "
    "- c6 lambda1_hat)` with c6 = 5 decays lambda1_hat towards `u_e tau_u*/c6`, about 100 times "
    "below lambda1 = 1/(1 - delta); the surge force then scales like u_e³ and often falls "
    "inside the HLQ's dead zone (|tau_u| <= tau_min sends 0). The diagnostic runs below hold "
    "lambda1_hat at 1 (c5 = 0): they fail the same way, later.",
    "",
    "This is a singularity of the line-of-sight guidance (11), (45), (22) at R_e = 0 that the "
    "proof of Theorem 1 does not see: it treats psi_r_dot as a bounded signal.",
    "",
]


def _drift(results: dict[str, RunRecord]) -> list[str]:
    """The slow drift of the yaw channel in the runs that keep the bound, measured."""
    rows = [(n, r.drift) for n, r in results.items() if r.drift is not None]
    if not rows:
        return []
    L = ["## The slow drift of the yaw channel", "",
         "In the runs that keep the bound, the yaw error grows slowly while R_e stays at its "
         "steady value: the leakage of (59) makes lambda2_hat decay as about exp(-c11 c12 t) = "
         "exp(-t/200), while the yaw moment needed to turn with the target against tau_wr does "
         "not shrink; by (54) tau_r = m33 lambda2_hat tau_r*, so r_e and psi_e must grow as "
         "1/lambda2_hat. Measured (t = 100 s, and at the end):", "",
         "| run | r_e [rad/s] | lambda2_hat | psi_e [rad] | exp(-t_end/200) |",
         "|---|---|---|---|---|"]
    for n, d in rows:
        T = results[n].summary["t_end"]
        L.append(f"| {n} | {d['r_e'][0]:.4g} → {d['r_e'][1]:.4g} | {d['lambda2_hat'][0]:.3f} → "
                 f"{d['lambda2_hat'][1]:.3f} | {d['psi_e'][0]:.3g} → {d['psi_e'][1]:.3g} | "
                 f"{math.exp(-T / 200.0):.3f} |")
    L += ["", "On longer horizons (measured to 1000 s in docs/equations.md §10) the runs still "
          "end ok with R_e at 8-9 mm, but lambda2_hat settles near 0.15 and the yaw loop turns "
          "loose (|r_e| up to about 1 rad/s between 400 and 600 s).", ""]
    return L


def render_report(results: dict[str, RunRecord], figures: bool,
                  csv_every: int, diagnostics: dict[str, RunRecord] | None = None,
                  ext: str = "png") -> str:
    """The Markdown report (tables, verdicts, the failure mechanism with measured numbers)."""
    from .. import __version__

    sim = next(iter(results.values()))  # T, Ts and log_every: those of every run
    window = rms_label(sim.summary)
    L = [
        "# Reproduction of Jiang, Mao, Su, Zheng (Symmetry 2021, 13, 2208)",
        "",
        f"Generated by `usvtrack paper` (usvtrack {__version__}). Paper preset (the equations and "
        "every choice the paper leaves open: the repository's `docs/equations.md`, §8–§9): "
        f"controller, quantizers, filters and adaptive laws at Ts = {sim.Ts:g} s (forward Euler), "
        f"zero-order hold, RK4 plant, horizon T = {sim.T:g} s. Each scenario is run with the "
        "hysteresis logarithmic quantizer (HLQ, delta = 0.01, tau_min = 0.005) and, for "
        "comparison, without quantization (`none`). Every metric uses every control sample; "
        f"`timeseries.csv` files keep every {csv_every * sim.log_every}-th sample.",
        "",
        "**The paper's claim** (Theorem 1, Section 4): all closed-loop signals stay bounded and "
        "R_e < b1(t) holds throughout, in all four scenarios.",
        "",
        "Columns: status; t_end = when the run ended [s]; max R_n = max R_e/b1 (< 1 keeps the "
        f"bound); RMS of R_e over the {window} [m]; transmissions per second of "
        "the surge force and yaw moment (samples at which the sent value changes); the rate of "
        "an unquantized link that sends every sample; the reduction factor.",
        "",
    ]
    verdicts = []
    for sc in SCENARIOS:
        rq, rn = results[f"paper-{sc}"], results[f"paper-{sc}-none"]
        kept = rq.ok
        verdicts.append((sc, kept, rn.ok))
        L += [f"## Scenario {sc}", "", f"{rq.description.split(';')[0]}.", "",
              f"| quantizer | status | t_end [s] | max R_n | RMS R_e, {window} [m] | tx/s tau_u "
              "| tx/s tau_r | unquantized link [1/s] | reduction u / r |",
              "|---|---|---|---|---|---|---|---|---|", _row(rq), _row(rn), ""]
        if kept:
            L.append(f"**Reproduces** the claim: R_e stayed inside b1(t) for the whole "
                     f"{sim.T:g} s (max R_n = {rq.summary['max_R_n']:.3f}) and the run "
                     "ended `ok`.")
        else:
            L.append(f"**Does not reproduce** the claim. {rq.message}.")
            if not rn.ok:
                L.append(f" Without quantization the run fails as well ({rn.message}), so the "
                         "quantizer is not the cause.")
        L.append("")
        if figures:
            d = rq.name
            e = ext
            L += [f"![trajectory {d}]({d}/fig2_trajectory.{e})",
                  f"![position errors {d}]({d}/fig3_position_errors.{e})",
                  f"![forces {d}]({d}/fig8_forces.{e})", "",
                  f"All figures of this run: `{d}/fig2_…fig8_*.{e}`; without quantization: "
                  f"`{d}-none/`.", ""]
    mech = {n: r.mechanism for n, r in results.items()}
    failing = [n for n, m in mech.items() if m is not None]
    L += ["## Where the published law fails, and why", ""]
    if not failing:
        L.append("All eight runs kept the prescribed bound; nothing to explain.")
    else:
        L += [
            "Measured in the failing runs (from their recorded signals):", "",
            *[_mechanism_text(n, mech[n]) for n in failing], "",
        ]
        los = all(mech[n]["R_e_min"] < 1e-3 and mech[n]["max_abs_psi_r_dot"] > 10.0
                  for n in failing)
        if los:
            L += _LOS_MECHANISM
            L.append("Minimum over 10 s <= t <= t_end - 2 s of the surge force needed to hold "
                     "speed, "
                     "`m11 f_u(u) - tau_wu - m22 v r` (negative = braking needed): "
                     + ", ".join(f"{n} {_f(r.min_required_thrust, '+.4f')}"
                                 for n, r in results.items()) + ".")
            L.append("")
            none_fail = [n for n in failing if n.endswith("-none")]
            if none_fail:
                L.append("The runs without quantization fail the same way ("
                         + ", ".join(f"{n} at t = {results[n].summary['t_end']:.2f} s"
                                     for n in none_fail)
                         + "), so the quantizer is not the cause.")
            if all(results[n].summary["max_R_n"] < 1.0 for n in failing):
                L.append("The prescribed-performance bound itself is never what fails: R_n stays "
                         "below 1 in every failing run (max R_n in the tables), because the funnel "
                         "only bounds R_e from above and R_e -> 0 is, for the transform (17), the "
                         "best case.")
            L += ["", "The preset is left exactly as docs/equations.md §9 states it; nothing here "
                  "is tuned.", ""]
        else:
            L += ["The failing runs do not all show the line-of-sight signature (R_e < 1 mm and "
                  "|psi_r_dot| > 10 rad/s); read their messages and numbers above.", ""]
    if diagnostics:
        L += ["### Diagnostic variants (not the paper preset)", "",
              "Each failing scenario rerun with one change, to test the mechanism: "
              "`lambda1-held` sets c5 = 0 so lambda1_hat stays at 1 (no leakage of the surge "
              "gain); `no-disturbance` sets k_d = 0. Outputs under `diagnostics/`.", "",
              f"| run | status | t_end [s] | max R_n | RMS R_e, {window} [m] |",
              "|---|---|---|---|---|"]
        for n, r in diagnostics.items():
            s_ = r.summary
            L.append(f"| {n} | **{shown_status(s_)}** | {s_['t_end']:.3f} | {s_['max_R_n']:.4f} | "
                     f"{_f(s_['rms_R_e_last_50s'])} |")
        L.append("")
    L += _drift(results)
    L += ["## Verdict", "", "| scenario | HLQ: claim reproduced | no quantizer: bound kept |",
          "|---|---|---|"]
    L += [f"| {sc} | {'yes' if k else 'no'} | {'yes' if n else 'no'} |" for sc, k, n in verdicts]
    L += ["", "Files: one directory per run (`timeseries.csv`, `summary.json`, `config.toml`, "
          "figures); `summaries.json` collects every summary and the measured mechanism; "
          "`figures/` holds the four-scenario overlays (`none_` prefix: without quantization).",
          "", "To rerun one case: `usvtrack config paper-II > II.toml && usvtrack run II.toml "
          "--out II`. The failure modes are analysed further in the repository's "
          "`docs/failure-modes.md`; a robust variant of the law that keeps the bound in all four "
          "scenarios (`usvtrack run robust-II --out DIR`) is described in `docs/robust.md`.", ""]
    return "\n".join(L)
