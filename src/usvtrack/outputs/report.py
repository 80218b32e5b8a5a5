"""``usvtrack paper``: the paper's four scenarios, with the HLQ and without quantization, and an
honest report of what reproduces."""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..config import Scenario, paper_scenario
from ..sim.batch import process_pool
from ..sim.metrics import failure_mechanism, required_surge_thrust
from ..sim.simulate import simulate
from .plots import ext

__all__ = ["run_paper", "RunRecord", "SCENARIOS", "VARIANTS"]

SCENARIOS = ("I", "II", "III", "IV")
VARIANTS = ("hlq", "none")


@dataclass(frozen=True)
class RunRecord:
    """What the report needs of one run: its configuration, summary and measured mechanism."""

    config: Scenario
    summary: dict[str, Any]
    mechanism: dict[str, Any] | None
    #: min over 10 s <= t <= t_end - 2 s of the surge force that holds speed
    min_required_thrust: float | None = None
    #: signals at t = 100 s and at the last sample (the yaw channel's slow drift)
    drift: dict[str, tuple[float, float]] | None = None

    @property
    def ok(self) -> bool:
        return self.summary["status"] == "ok"

    @property
    def status(self) -> str:
        return self.summary["status"]

    @property
    def message(self) -> str:
        return self.summary["message"]


def _run_one(cfg: Scenario, out: Path, log_every: int, csv_every: int,
             figures: bool) -> RunRecord:
    """Simulate one run and write its outputs (executed in a worker process)."""
    r = simulate(cfg, log_every=log_every)
    r.save(out, every=csv_every, format="csv")
    if figures:
        from .plots import save_figures

        save_figures(r, out)
    window = (r.t >= 10.0) & (r.t <= r.summary["t_end"] - 2.0)  # before any final blow-up
    req = required_surge_thrust(r)[window]
    drift = None
    if r.ok and all(n in r for n in ("r_e", "lambda2_hat", "psi_e")) and r.t[-1] > 100.0:
        i = int(np.searchsorted(r.t, 100.0))
        drift = {n: (float(r[n][i]), float(r[n][-1])) for n in ("r_e", "lambda2_hat", "psi_e")}
    return RunRecord(cfg, r.summary, failure_mechanism(r), float(req.min()) if req.size else None,
                     drift)


def _overview(cfgs: list[Scenario], out: Path, prefix: str, log_every: int) -> None:
    """Four-scenario overlay figures (the runs are recomputed: deterministic and cheap)."""
    from .plots import save_overview

    save_overview([simulate(c, log_every=log_every) for c in cfgs], out, prefix=prefix)


def _diagnostic_variants(sc: str) -> list[Scenario]:
    base = paper_scenario(sc)
    out = []
    for label, cfg in (
        ("lambda1-held", base.replace(controller=base.controller.replace(c5=0.0))),
        ("no-disturbance", base.replace(disturbance=base.disturbance.replace(k_d=0.0))),
    ):
        out.append(cfg.replace(name=f"{base.name}-{label}",
                               description=f"diagnostic variant of {base.name}: {label}"))
    return out


def run_paper(out: str | Path, *, log_every: int = 1, csv_every: int = 10,
              figures: bool = True, workers: int | None = None,
              echo=print) -> dict[str, RunRecord]:
    """Run the four scenarios with the HLQ and without quantization, write every run's outputs
    under ``out`` and the report ``out/report.md``.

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
        Worker processes (default: the number of CPUs, at most 8). Results do not depend on it.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    workers = workers or min(8, os.cpu_count() or 1)
    cfgs = [paper_scenario(sc, quantizer=q) for sc in SCENARIOS for q in VARIANTS]
    with process_pool(workers) as pool:
        futs = {c.name: pool.submit(_run_one, c, out / c.name, log_every, csv_every, figures)
                for c in cfgs}
        if figures:
            extra = [pool.submit(_overview, [c for c in cfgs if c.quantizer_u.kind == q],
                                 out / "figures", "" if q == "hlq" else f"{q}_", log_every)
                     for q in VARIANTS]
        runs: dict[str, RunRecord] = {}
        for name, f in futs.items():
            runs[name] = f.result()
            s = runs[name].summary
            echo(f"{name:<16} {s['status']:<12} t_end={s['t_end']:8.3f} s  "
                 f"max R_n={s['max_R_n']:.4f}")
        dcfgs = [c for sc in SCENARIOS if not runs[f"paper-{sc}"].ok
                 for c in _diagnostic_variants(sc)]
        dfuts = {c.name: pool.submit(_run_one, c, out / "diagnostics" / c.name, log_every,
                                     csv_every, False) for c in dcfgs}
        diagnostics = {}
        for name, f in dfuts.items():
            diagnostics[name] = f.result()
            echo(f"{name:<28} {diagnostics[name].status:<12} "
                 f"t_end={diagnostics[name].summary['t_end']:8.3f} s  (diagnostic)")
        if figures:
            for f in extra:
                f.result()
    (out / "summaries.json").write_text(json.dumps(
        {n: {"summary": r.summary, "mechanism": r.mechanism}
         for n, r in {**runs, **diagnostics}.items()}, indent=2) + "\n", encoding="utf-8")
    (out / "report.md").write_text(render_report(runs, figures, csv_every, diagnostics),
                                   encoding="utf-8")
    echo(f"report: {out / 'report.md'}")
    return runs


def _f(x: Any, fmt: str = ".4g") -> str:
    return "—" if x is None else format(x, fmt)


def _row(r: RunRecord) -> str:
    s = r.summary
    link = s["unquantized_per_s"]
    red_u = "—" if not s["transmissions_per_s_u"] else f"{link / s['transmissions_per_s_u']:.0f}x"
    red_r = "—" if not s["transmissions_per_s_r"] else f"{link / s['transmissions_per_s_r']:.0f}x"
    return (f"| {s['quantizer_u']} | **{s['status']}** | {s['t_end']:.3f} | "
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
                  csv_every: int, diagnostics: dict[str, RunRecord] | None = None) -> str:
    """The Markdown report (tables, verdicts, the failure mechanism with measured numbers)."""
    from .. import __version__

    any_r = next(iter(results.values()))
    sim = any_r.config.simulation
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
        "bound); RMS of R_e over the last 50 s of the horizon [m]; transmissions per second of "
        "the surge force and yaw moment (samples at which the sent value changes); the rate of "
        "an unquantized link that sends every sample; the reduction factor.",
        "",
    ]
    verdicts = []
    for sc in SCENARIOS:
        rq, rn = results[f"paper-{sc}"], results[f"paper-{sc}-none"]
        kept = rq.ok
        verdicts.append((sc, kept, rn.ok))
        L += [f"## Scenario {sc}", "", f"{rq.config.description.split(';')[0]}.", "",
              "| quantizer | status | t_end [s] | max R_n | RMS R_e last 50 s [m] | tx/s tau_u "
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
            d = rq.config.name
            e = ext()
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
              "| run | status | t_end [s] | max R_n | RMS R_e last 50 s [m] |",
              "|---|---|---|---|---|"]
        for n, r in diagnostics.items():
            s_ = r.summary
            L.append(f"| {n} | **{s_['status']}** | {s_['t_end']:.3f} | {s_['max_R_n']:.4f} | "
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
