"""Standard manoeuvres of a vessel model: the turning circle and the zig-zag test.

``usvtrack manoeuvre MODEL turning-circle|zigzag --out DIR``. The vessel starts on a steady
straight run at ``speed`` (the surge force that holds it, ``d11(u0) u0``, is applied throughout),
heading 0, in calm water, without quantization, and then

* **turning circle**: a constant yaw moment ``tau_r``; measured: the advance and the transfer
  at 90° of heading change, the tactical diameter (the transfer at 180°) and the steady turning
  diameter (twice the mean radius of the last full turn about its centre);
* **zig-zag**: the yaw moment ``±tau_r`` flipped whenever the heading passes ``±angle`` (10°);
  measured: the time to the first flip and the first and second overshoot angles.

The vessels are τ-actuated, so the yaw moment stands in for the rudder angle of the ITTC
procedures (7.5-04-02-01); the numbers are those of the procedures, measured on that input.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..config import Scenario
from ..control.openloop import OpenLoopParams, ZigZagParams
from ..control.quantizer import NoQuantizer
from ..core.files import atomic_dir
from ..core.params import ConfigError
from ..models import VESSELS
from ..models.disturbance import NoDisturbanceParams
from ..sim.simulate import simulate

__all__ = ["manoeuvre", "scenario", "turning_numbers", "zigzag_numbers", "KINDS",
           "DEFAULTS"]

KINDS = ("turning-circle", "zigzag")
#: per model: approach speed [m/s] and yaw moment of the manoeuvres. The Otter's: half its
#: maximum speed, and a moment its propellers give together with the approach thrust, both
#: ahead and below N_MAX (models/otter.py)
DEFAULTS = {"paper": (0.5, 0.002), "supply": (0.5, 0.002), "cybership2": (0.5, 0.5),
            "otter": (1.5, 35.0)}


def scenario(model: str, kind: str, speed: float | None = None, tau_r: float | None = None,
             angle_deg: float = 10.0, T: float | None = None, Ts: float = 0.01,
             params: Any = None) -> Scenario:
    """The scenario of a manoeuvre (see the module docstring), of the model with ``params``
    (None: its defaults)."""
    if kind not in KINDS:
        raise ConfigError("MANOEUVRE", kind, f"must be one of {', '.join(KINDS)}")
    comp = VESSELS.get(model, "MODEL")
    u0_default, tr_default = DEFAULTS.get(model, (0.5, 0.01))
    u0 = u0_default if speed is None else float(speed)
    tr = tr_default if tau_r is None else float(tau_r)
    if not u0 > 0:
        raise ConfigError("--speed", u0, "must be a number > 0")
    params = comp.params_class() if params is None else params
    tau_u = float(comp.damping_matrix(params, (u0, 0.0, 0.0))[0, 0] * u0)  # holds u0
    ctrl = (OpenLoopParams(tau_u=tau_u, tau_r=tr) if kind == "turning-circle"
            else ZigZagParams(tau_u=tau_u, tau_r=tr, angle=math.radians(angle_deg)))
    T = T if T is not None else (600.0 if kind == "turning-circle" else 300.0)
    s = Scenario(name=f"{model}-{kind}", vessel=params, controller=ctrl,
                 disturbance=NoDisturbanceParams(), quantizer_u=NoQuantizer(),
                 quantizer_r=NoQuantizer())
    s = s.replace(description=f"{kind} of the {model} vessel at {u0:g} {comp.unit('speed')}, "
                              f"tau_r = {tr:g} {comp.unit('moment')}",
                  initial=s.initial.replace(x=0.0, y=0.0, psi=0.0, u=u0, v=0.0, r=0.0),
                  performance=s.performance.replace(b0=1e9, b_inf=1e9),
                  simulation=s.simulation.replace(T=T, Ts=Ts))
    return s


def _at(psi: np.ndarray, target: float, *cols: np.ndarray) -> list[float] | None:
    """Values of ``cols`` where the unwrapped heading change first reaches ``target``."""
    i = np.flatnonzero(np.abs(psi) >= target)
    if not i.size or i[0] == 0:
        return None
    k = i[0]
    w = (target - abs(psi[k - 1])) / (abs(psi[k]) - abs(psi[k - 1]))
    return [float(c[k - 1] + w * (c[k] - c[k - 1])) for c in cols]


def turning_numbers(res) -> dict[str, Any]:
    """Advance, transfer, tactical and steady turning diameters of a turning-circle run."""
    psi = res["psi"] - res["psi"][0]
    x, y = res["x"] - res["x"][0], res["y"] - res["y"][0]
    a90 = _at(psi, math.pi / 2, x, y)
    a180 = _at(psi, math.pi, x, y)
    out: dict[str, Any] = {"advance": a90[0] if a90 else None,
                           "transfer": abs(a90[1]) if a90 else None,
                           "tactical_diameter": abs(a180[1]) if a180 else None,
                           "steady_diameter": None, "steady_speed": None}
    last = np.flatnonzero(np.abs(psi) >= abs(psi[-1]) - 2 * math.pi)
    if abs(psi[-1]) > 4 * math.pi and last.size > 10:  # two full turns: the last is steady
        xs, ys = x[last[0]:], y[last[0]:]
        cx, cy = xs.mean(), ys.mean()
        out["steady_diameter"] = float(2 * np.hypot(xs - cx, ys - cy).mean())
        out["steady_speed"] = float(np.hypot(res["u"][last[0]:], res["v"][last[0]:]).mean())
    return out


def zigzag_numbers(res, angle_deg: float) -> dict[str, Any]:
    """Time to the first flip and the first and second overshoot angles [deg]."""
    t = res.t
    dpsi = np.degrees(res["psi"] - res["psi"][0])
    sign = res["zigzag_sign"]
    flips = np.flatnonzero(sign[1:] != sign[:-1]) + 1
    out: dict[str, Any] = {"time_to_first_flip": float(t[flips[0]]) if flips.size else None,
                           "overshoot_1": None, "overshoot_2": None, "note": ""}
    for n in (1, 2):
        if flips.size > n:
            seg = dpsi[flips[n - 1]:flips[n]]
            peak = seg.max() if n == 1 else -seg.min()
            out[f"overshoot_{n}"] = float(peak - angle_deg)
    if flips.size < 3:
        out["note"] = (f"the heading did not come back past the other side within the run "
                       f"(heading change between {dpsi.min():.4g} and {dpsi.max():.4g} deg): "
                       "the yaw moment cannot stop the turn — the model is directionally "
                       "unstable at this moment")
    return out


#: the kind of quantity of each number a manoeuvre reports
_QUANTITY = {"speed": "speed", "tau_u": "force", "tau_r": "moment", "advance": "length",
             "transfer": "length", "tactical_diameter": "length", "steady_diameter": "length",
             "steady_speed": "speed", "time_to_first_flip": "time", "overshoot_1": "angle",
             "overshoot_2": "angle"}


def units_of(vessel: type) -> dict[str, str]:
    """The unit of each number a manoeuvre of ``vessel`` reports (its model's system:
    :meth:`usvtrack.Vessel.unit`)."""
    return {k: vessel.unit(q) for k, q in _QUANTITY.items()}


def _value(v: Any) -> str:
    return format(v, ".4g") if isinstance(v, float) else str(v)


def manoeuvre(model: str, kind: str, out: str | Path, *, speed: float | None = None,
              tau_r: float | None = None, angle_deg: float = 10.0, T: float | None = None,
              figures: bool = True, overwrite: bool = False) -> dict[str, Any]:
    """Run a manoeuvre and write its record, ``manoeuvre.json``, ``manoeuvre.md`` and figures
    into ``out`` (whole or not at all); returns the numbers."""
    s = scenario(model, kind, speed, tau_r, angle_deg, T)
    res = simulate(s)
    nums = (turning_numbers(res) if kind == "turning-circle"
            else zigzag_numbers(res, angle_deg))
    nums = {"model": model, "manoeuvre": kind, "speed": s.initial.u,
            "tau_u": s.controller.tau_u, "tau_r": s.controller.tau_r, **nums}
    units = units_of(s.component("vessel"))
    nums["units"] = {k: units[k] for k in nums if k in units}
    with atomic_dir(out, overwrite) as tmp:
        res.write(tmp, every=10)
        (tmp / "manoeuvre.json").write_text(json.dumps(nums, indent=2) + "\n", encoding="utf-8")
        note = s.component("vessel").units_note()
        lines = [f"# {kind} of the {model} vessel", "", s.description, "",
                 *([note + ".", ""] if note else []),
                 "| quantity | value | unit |", "|---|---|---|"]
        lines += [f"| {k} | {_value(v)} | {units.get(k, '')} |" for k, v in nums.items()
                  if k != "units"]
        (tmp / "manoeuvre.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
        if figures:
            _figures(res, kind, tmp)
    return nums


def _figures(res, kind: str, out: Path) -> None:
    import matplotlib.pyplot as plt

    from ..outputs.plots import ext

    fig = manoeuvre_figure(res, kind)
    fig.savefig(out / f"manoeuvre.{ext()}")
    plt.close(fig)


def manoeuvre_figure(res, kind: str):
    """The track (the turning circle's advance at 90° and its tactical diameter at 180°
    marked) and, for a turning circle, the yaw rate and speed settling to the steady turn; for
    a zig-zag, the heading against the moment's sign. Units: the vessel model's."""
    import matplotlib.pyplot as plt

    from ..outputs.plots import _fs

    vessel = res.config.component("vessel")
    m, speed = vessel.unit("length"), vessel.unit("speed")
    fig, (a1, a2) = plt.subplots(1, 2, figsize=_fs(10.0, 4.2))
    x, y = res["x"] - res["x"][0], res["y"] - res["y"][0]
    a1.plot(y, x, color="tab:blue")
    if kind == "turning-circle":
        psi = res["psi"] - res["psi"][0]
        for angle, what in ((math.pi / 2, "90°: advance, transfer"), (math.pi, "180°: tactical")):
            at = _at(psi, angle, x, y)
            if at is not None:
                a1.plot(at[1], at[0], "o", color="tab:red", ms=5)
                a1.annotate(what, (at[1], at[0]), textcoords="offset points", xytext=(6, 4),
                            fontsize=8)
    a1.set_xlabel(f"y (transfer) [{m}]")
    a1.set_ylabel(f"x (advance) [{m}]")
    a1.set_aspect("equal", adjustable="datalim")
    a1.set_title(f"{res.config.name}: track")
    if kind == "zigzag":
        a2.plot(res.t, np.degrees(res["psi"] - res["psi"][0]), color="tab:blue",
                label="heading change")
        a2.plot(res.t, 10.0 * res["zigzag_sign"], color="tab:orange", lw=0.8,
                label="moment sign x 10")
        a2.set_ylabel("heading change [deg]")
        a2.legend(loc="best")
    else:
        a2.plot(res.t, np.degrees(res["r"]), color="tab:blue", label="yaw rate")
        a2.set_ylabel(f"yaw rate [deg/{vessel.unit('time')}]")
        b2 = a2.twinx()
        b2.plot(res.t, np.hypot(res["u"], res["v"]), color="tab:green", ls="--", label="speed")
        b2.set_ylabel(f"speed [{speed}]")
        b2.grid(False)
        lines = a2.get_lines() + b2.get_lines()
        a2.legend(lines, [ln.get_label() for ln in lines], loc="center right")
        turn = np.flatnonzero(np.abs(res["psi"] - res["psi"][0]) >= 2 * math.pi)
        if turn.size:  # the first full turn: the settling, not the hundreds of steady turns
            a2.set_xlim(0.0, float(res.t[turn[0]]))
        a2.set_title("settling to the steady turn (first full turn)", fontsize=9)
    a2.set_xlabel(f"t [{vessel.unit('time')}]")
    fig.subplots_adjust(left=0.08, right=0.92, bottom=0.13, top=0.9, wspace=0.35)
    return fig
