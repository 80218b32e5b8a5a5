"""Fair comparisons: one scenario under several controller/quantizer variants.

Each variant changes one thing of the base scenario, so differences in the table are caused by
that one thing:

* ``paper`` — the base scenario as given;
* ``no-ppc`` — the same backstepping/DSC law without the prescribed-performance transform
  (``controller.transform = "none"``: the law acts on R_e itself, V1 = R_e²/2);
* ``known-quantizer`` — the quantizer assumed known: λ̂ fixed at λ = 1/(1 − δ) (c5 = c11 = 0);
* ``static-log`` — a static logarithmic quantizer (no hysteresis) with the same δ and τ_min;
* ``no-quantizer`` — the controller's commands reach the thrusters unquantized;
* ``robust`` — the robust variant (``controller = "robust"``, the paper's gains otherwise).

The base's actuator limits (``[actuator]``) apply to every variant.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from ..config import Scenario
from ..control.paper import PaperControllerParams, RobustControllerParams
from ..control.quantizer import LogQuantizer, NoQuantizer
from ..core.params import ConfigError
from ..outputs.tables import write_table
from ..sim.metrics import rms_label, rms_window, shown_status
from ..sim.result import Result
from ..sim.simulate import simulate

__all__ = ["VARIANTS", "variant", "compare", "compared", "COMPARE_COLUMNS"]


def _known(s: Scenario) -> Scenario:
    lam_u = 1.0 / (1.0 - getattr(s.quantizer_u, "delta", 0.0))
    lam_r = 1.0 / (1.0 - getattr(s.quantizer_r, "delta", 0.0))
    return s.replace(controller=s.controller.replace(c5=0.0, c11=0.0, lambda1_hat0=lam_u,
                                                     lambda2_hat0=lam_r))


def _static(s: Scenario) -> Scenario:
    def conv(q):
        if q.kind == "none":
            return q
        return LogQuantizer(delta=q.delta, tau_min=q.tau_min)

    return s.replace(quantizer_u=conv(s.quantizer_u), quantizer_r=conv(s.quantizer_r))


def _robust(s: Scenario) -> Scenario:
    base = {k: getattr(s.controller, k) for k in s.controller.field_names()
            if k not in ("eps1", "eps2") and k in RobustControllerParams.field_names()}
    return s.replace(controller=RobustControllerParams(**base))


#: registry: variant name -> (description, transformation of the base scenario)
VARIANTS: dict[str, tuple[str, Callable[[Scenario], Scenario]]] = {
    "paper": ("the base scenario as given", lambda s: s),
    "no-ppc": ("same law without the tangent transform (17)",
               lambda s: s.replace(controller=s.controller.replace(transform="none"))),
    "known-quantizer": ("lambda_hat fixed at 1/(1 - delta), no adaptation of (36), (59)",
                        _known),
    "static-log": ("static logarithmic quantizer, no hysteresis", _static),
    "no-quantizer": ("commands sent unquantized",
                     lambda s: s.replace(quantizer_u=NoQuantizer(), quantizer_r=NoQuantizer())),
    "robust": ("the robust variant (docs/robust.md)", _robust),
}

COMPARE_COLUMNS = ("variant", "status", "t_end", "max_R_n", "bound_kept", "rms_R_e_last_50s",
                   "effort_u",
                   "effort_r", "transmissions_per_s_u", "transmissions_per_s_r",
                   "saturated_s_u", "saturated_s_r")


#: variants that change the paper law's own parameters
_PAPER_ONLY = ("no-ppc", "known-quantizer", "robust")


def variant(base: Scenario, name: str) -> Scenario:
    """The scenario of one variant (see :data:`VARIANTS`)."""
    if name not in VARIANTS:
        raise ConfigError("--variants", name, f"unknown variant; known: {', '.join(VARIANTS)}")
    if name in _PAPER_ONLY and not isinstance(base.controller, PaperControllerParams):
        raise ConfigError("--variants", name, f"changes the paper law; the scenario's "
                          f"controller is {base.controller_name!r}")
    s = VARIANTS[name][1](base)
    return s.replace(name=name, description=f"{base.name}: {VARIANTS[name][0]}")


def compare(base: Scenario, out: str | Path, names: Sequence[str] = tuple(VARIANTS),
            figures: bool = True, echo=print) -> dict[str, Result]:
    """Run ``base`` under each variant; write their outputs, overlay figures and a table."""
    cfgs = [variant(base, n) for n in names]  # validate every name before running anything
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    results: dict[str, Result] = {}
    for c in cfgs:
        r = simulate(c)
        r.save(out / c.name, every=10, format="csv")
        results[c.name] = r
        echo(f"{c.name:<16} {shown_status(r.summary):<12} max R_n = "
             f"{r.summary['max_R_n']:.4f}")
    rows = [_row(n, r) for n, r in results.items()]
    write_table(rows, COMPARE_COLUMNS, out / "compare", caption=f"Comparison on {base.name}")
    if figures:
        from ..outputs.plots import save_comparison

        save_comparison(list(results.values()), out, compared(list(results.values())))
    (out / "compare.md").write_text(
        _markdown(base, rows, figures, compared(list(results.values()))), encoding="utf-8")
    return results


def _row(name: str, r: Result) -> dict[str, Any]:
    s = r.summary
    return {"variant": name, **{k: s[k] for k in COMPARE_COLUMNS[1:]}}


def _fmt(v: Any) -> str:
    if v is None:
        return "—"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def _markdown(base: Scenario, rows: list[dict[str, Any]], figures: bool,
              quantities: Sequence[str]) -> str:
    window = rms_label({"rms_window_s": rms_window(base.simulation)})
    L = [f"# Comparison on {base.name}", "", base.description, "",
         "`bound_kept`: R_e stayed below b1(t) at every sample (a law without the prescribed-"
         "performance transform, `no-ppc`, is not stopped at the bound, so it may end `ok` "
         f"outside it); `rms_R_e_last_50s` is over the {window}. Control effort is ∫X² dt "
         "and ∫N² dt of the forces the thrusters applied; transmissions per second count "
         "changes of the sent value (an unquantized link sends "
         f"{1.0 / base.simulation.Ts:.0f} per second); saturated time is that with an "
         "actuator limit active.", "",
         "| " + " | ".join(COMPARE_COLUMNS) + " |", "|" + "---|" * len(COMPARE_COLUMNS)]
    L += ["| " + " | ".join(_fmt(r[c]) for c in COMPARE_COLUMNS) + " |" for r in rows]
    L += ["", "Variants: " + "; ".join(f"`{r['variant']}` — {VARIANTS[r['variant']][0]}"
                                       for r in rows) + "."]
    if figures:
        from ..outputs.plots import ext

        L += ["", *[f"![{q}](compare_{q}.{ext()})" for q in quantities]]
    return "\n".join(L) + "\n"


COMPARE_QUANTITIES = ("R_e", "psi_e", "u_e", "r_e", "Q_tau_u", "Q_tau_r", "lambda1_hat",
                      "lambda2_hat")


def compared(results: Sequence[Result]) -> list[str]:
    """The overlay quantities that every compared run records."""
    return [q for q in COMPARE_QUANTITIES if all(q in r for r in results)]
