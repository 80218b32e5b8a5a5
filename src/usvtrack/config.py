"""Scenarios: the complete, validated configuration of one run, and its TOML form.

A scenario file has one table per concept::

    [scenario]      name, description
    [vessel]        Table 1
    [target]        virtual target (9)
    [initial]       η(0), ν(0)
    [disturbance]   (73)
    [performance]   b1(t)
    [controller]    name = "paper" and the gains of (22)–(59)
    [rbf]           centres and widths
    [quantizer.u]   kind = "hlq" | "log" | "none", delta, tau_min (surge force)
    [quantizer.r]   the same for the yaw moment
    [actuator]      optional saturation before the quantizers (off in the paper preset)
    [simulation]    Ts, T, log_every, divergence_bound

Missing keys take the paper preset's defaults; unknown keys, wrong types and values out of range are
errors (:class:`~usvtrack.params.ConfigError`) naming the field, the value and what is allowed.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .actuator import ActuatorParams
from .controllers import CONTROLLERS, PaperControllerParams
from .disturbance import DisturbanceParams
from .funnel import PerformanceParams
from .params import ConfigError, Params, param
from .quantizer import QUANTIZERS, HysteresisLogQuantizer
from .rbf import RBFParams
from .reference import TargetParams
from .vessel import VesselParams

__all__ = ["InitialState", "SimulationParams", "Scenario", "load_config", "loads", "dumps",
           "paper_scenario", "PRESETS", "preset"]


@dataclass(frozen=True)
class InitialState(Params):
    """Initial pose ``η(0) = [x, y, ψ]`` and body velocities ``ν(0) = [u, v, r]``."""

    section = "initial"
    x: float = param(-5.0, unit="m", doc="initial x")
    y: float = param(-5.0, unit="m", doc="initial y")
    psi: float = param(0.45, unit="rad", doc="initial heading")
    u: float = param(0.0, unit="m/s", doc="initial surge speed")
    v: float = param(0.0, unit="m/s", doc="initial sway speed")
    r: float = param(0.0, unit="rad/s", doc="initial yaw rate")


@dataclass(frozen=True)
class SimulationParams(Params):
    """Sampled-data simulation (SPEC.md §9): controller at ``Ts``, zero-order hold, RK4 plant."""

    section = "simulation"
    Ts: float = param(0.001, lo=0.0, hi=1.0, lo_open=True, unit="s",
                      doc="control sample time = RK4 step")
    T: float = param(200.0, lo=0.0, hi=1e6, lo_open=True, unit="s", doc="horizon")
    log_every: int = param(1, lo=1, kind=int, doc="record every N-th control sample")
    divergence_bound: float = param(1e6, lo=0.0, lo_open=True,
                                    doc="a run is 'diverged' once |u|, |v|, |r| or |tau| exceed it")

    def validate(self) -> None:
        if self.T < self.Ts:
            raise ConfigError("simulation.T", self.T, f"must be >= simulation.Ts = {self.Ts:g}")
        if self.n_steps > 50_000_000:
            raise ConfigError("simulation.T", self.T,
                              f"T/Ts must be <= 5e7 samples (got {self.n_steps})")

    @property
    def n_steps(self) -> int:
        """Number of RK4 steps ``N = round(T/Ts)``; samples are taken at ``k Ts``, k = 0 … N."""
        return int(round(self.T / self.Ts))


_SECTIONS = ("scenario", "vessel", "target", "initial", "disturbance", "performance",
             "controller", "rbf", "quantizer", "actuator", "simulation")


@dataclass(frozen=True)
class Scenario:
    """One complete run configuration (all parts validated; see the module docstring)."""

    name: str = "custom"
    description: str = ""
    vessel: VesselParams = field(default_factory=VesselParams)
    target: TargetParams = field(default_factory=TargetParams)
    initial: InitialState = field(default_factory=InitialState)
    disturbance: DisturbanceParams = field(default_factory=DisturbanceParams)
    performance: PerformanceParams = field(default_factory=PerformanceParams)
    controller_name: str = "paper"
    controller: PaperControllerParams = field(default_factory=PaperControllerParams)
    rbf: RBFParams = field(default_factory=RBFParams)
    quantizer_u: Params = field(default_factory=HysteresisLogQuantizer)
    quantizer_r: Params = field(default_factory=HysteresisLogQuantizer)
    actuator: ActuatorParams = field(default_factory=ActuatorParams)
    simulation: SimulationParams = field(default_factory=SimulationParams)

    def __post_init__(self) -> None:
        if self.controller_name not in CONTROLLERS:
            raise ConfigError("controller.name", self.controller_name,
                              f"unknown controller; known: {', '.join(CONTROLLERS)}")
        want = CONTROLLERS[self.controller_name].params_class
        if type(self.controller) is not want:
            raise ConfigError("controller", type(self.controller).__name__,
                              f"controller {self.controller_name!r} takes {want.__name__}")
        if not self.R_e0 < self.b1_0:
            raise ConfigError(
                "performance.b0", self.b1_0,
                f"must be > R_e(0) = {self.R_e0:.6g} (initial distance to the target): "
                "(15) needs b1(0) > R_e(0)")

    @property
    def R_e0(self) -> float:
        """Initial distance to the target ``R_e(0)``."""
        return math.hypot(self.target.x_d0 - self.initial.x, self.target.y_d0 - self.initial.y)

    @property
    def b1_0(self) -> float:
        """``b1(0) = b0``."""
        return self.performance.b0

    def replace(self, **changes: Any) -> Scenario:
        """A copy with some parts replaced (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """Nested plain dict in the TOML layout."""
        return {
            "scenario": {"name": self.name, "description": self.description},
            "vessel": self.vessel.to_dict(),
            "target": self.target.to_dict(),
            "initial": self.initial.to_dict(),
            "disturbance": self.disturbance.to_dict(),
            "performance": self.performance.to_dict(),
            "controller": {"name": self.controller_name, **self.controller.to_dict()},
            "rbf": self.rbf.to_dict(),
            "quantizer": {
                "u": {"kind": self.quantizer_u.kind, **self.quantizer_u.to_dict()},
                "r": {"kind": self.quantizer_r.kind, **self.quantizer_r.to_dict()},
            },
            "actuator": self.actuator.to_dict(),
            "simulation": self.simulation.to_dict(),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Scenario:
        """Build from the TOML layout; every field validated, unknown keys rejected."""
        if not isinstance(data, dict):
            raise ConfigError("(file)", data, "must be a TOML document of tables")
        for key in data:
            if key not in _SECTIONS:
                raise ConfigError(key, data[key],
                                  f"unknown section; allowed: {', '.join(_SECTIONS)}")
        meta = _table(data, "scenario")
        for key in meta:
            if key not in ("name", "description"):
                raise ConfigError(f"scenario.{key}", meta[key],
                                  "unknown key; allowed keys: name, description")
        name = meta.get("name", "custom")
        desc = meta.get("description", "")
        for k, v in (("name", name), ("description", desc)):
            if not isinstance(v, str):
                raise ConfigError(f"scenario.{k}", v, "must be a string")
        ctrl = dict(_table(data, "controller"))
        cname = ctrl.pop("name", "paper")
        if cname not in CONTROLLERS:
            raise ConfigError("controller.name", cname,
                              f"unknown controller; known: {', '.join(CONTROLLERS)}")
        cparams = CONTROLLERS[cname].params_class.from_dict(ctrl, "controller")
        quant = _table(data, "quantizer")
        for key in quant:
            if key not in ("u", "r"):
                raise ConfigError(f"quantizer.{key}", quant[key],
                                  "unknown key; allowed: u (surge force), r (yaw moment)")
        qs = {ch: _quantizer(_table(quant, ch, f"quantizer.{ch}"), f"quantizer.{ch}")
              for ch in ("u", "r")}
        return cls(
            name=name,
            description=desc,
            vessel=VesselParams.from_dict(_table(data, "vessel")),
            target=TargetParams.from_dict(_table(data, "target")),
            initial=InitialState.from_dict(_table(data, "initial")),
            disturbance=DisturbanceParams.from_dict(_table(data, "disturbance")),
            performance=PerformanceParams.from_dict(_table(data, "performance")),
            controller_name=cname,
            controller=cparams,
            rbf=RBFParams.from_dict(_table(data, "rbf")),
            quantizer_u=qs["u"],
            quantizer_r=qs["r"],
            actuator=ActuatorParams.from_dict(_table(data, "actuator")),
            simulation=SimulationParams.from_dict(_table(data, "simulation")),
        )


def _table(data: dict[str, Any], key: str, path: str | None = None) -> dict[str, Any]:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise ConfigError(path or key, value, "must be a table")
    return value


def _quantizer(data: dict[str, Any], path: str) -> Params:
    data = dict(data)
    kind = data.pop("kind", "hlq")
    if kind not in QUANTIZERS:
        raise ConfigError(f"{path}.kind", kind,
                          f"unknown quantizer; known: {', '.join(QUANTIZERS)}")
    return QUANTIZERS[kind].from_dict(data, path)


def loads(text: str) -> Scenario:
    """Parse and validate a scenario from TOML text."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError("(file)", "<toml>", f"is not valid TOML: {exc}") from None
    return Scenario.from_dict(data)


def load_config(path: str | Path) -> Scenario:
    """Load and validate a scenario file (or a preset name such as ``"paper-II"``).

    Raises
    ------
    ConfigError
        With a one-line message naming the field, the value and what is allowed.
    """
    p = Path(path)
    if not p.exists() and str(path) in PRESETS:
        return preset(str(path))
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError("(file)", str(path), "no such file (nor a preset: "
                          + ", ".join(PRESETS) + ")") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError("(file)", str(path), f"cannot be read: {exc}") from None
    return loads(text)


# ---------------------------------------------------------------------------------------------
# presets
# ---------------------------------------------------------------------------------------------
_PAPER = {  # SPEC.md §8: η(0) and k_d per scenario; ν(0) = 0
    "I": (-5.0, -5.0, 0.01),
    "II": (-5.0, -5.0, 0.04),
    "III": (-10.0, -10.0, 0.01),
    "IV": (-10.0, -10.0, 0.04),
}


def paper_scenario(which: str, quantizer: str = "hlq", controller: str = "paper") -> Scenario:
    """The paper preset of Scenario ``which`` (``"I"`` … ``"IV"``, ``"paper-I"`` …).

    Parameters
    ----------
    which : str
        Scenario numeral (a ``paper-`` or ``robust-`` prefix is accepted).
    quantizer : str
        ``"hlq"`` (the paper), or ``"log"``/``"none"`` for comparison runs.
    controller : str
        ``"paper"`` (the published law), or ``"robust"`` for the same scenario under the
        robust variant (``robust-I`` …; the paper's gains, the robust switches on).
    """
    key = which.removeprefix("paper-").removeprefix("robust-")
    if which.startswith("robust-"):
        controller = "robust"
    if key not in _PAPER:
        raise ConfigError("scenario", which, "must be one of I, II, III, IV (or paper-I …)")
    if quantizer not in QUANTIZERS:
        raise ConfigError("quantizer", quantizer, f"must be one of {', '.join(QUANTIZERS)}")
    if controller not in CONTROLLERS:
        raise ConfigError("controller", controller, f"must be one of {', '.join(CONTROLLERS)}")
    x0, y0, k_d = _PAPER[key]
    suffix = "" if quantizer == "hlq" else f"-{quantizer}"
    qcls = QUANTIZERS[quantizer]
    return Scenario(
        name=f"{controller}-{key}{suffix}",
        description=(f"Jiang et al. (2021) Scenario {key}: eta(0) = [{x0:g}, {y0:g}, 0.45], "
                     f"nu(0) = 0, k_d = {k_d:g}; quantizer: {quantizer}; controller: "
                     f"{controller}"),
        initial=InitialState(x=x0, y=y0, psi=0.45),
        disturbance=DisturbanceParams(k_d=k_d),
        controller_name=controller,
        controller=CONTROLLERS[controller].params_class(),
        quantizer_u=qcls(),
        quantizer_r=qcls(),
    )


PRESETS: tuple[str, ...] = (tuple(f"paper-{k}" for k in _PAPER)
                            + tuple(f"robust-{k}" for k in _PAPER))


def preset(name: str) -> Scenario:
    """A named preset (see :data:`PRESETS`)."""
    if name not in PRESETS:
        raise ConfigError("preset", name, f"unknown preset; known: {', '.join(PRESETS)}")
    return paper_scenario(name)


# ---------------------------------------------------------------------------------------------
# writing
# ---------------------------------------------------------------------------------------------
def _fmt(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)  # 'inf' is valid TOML
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    raise TypeError(type(value))


def _comment(cls: type, name: str) -> str:
    m = cls.field_meta(name)
    bits = [m["doc"]] if m["doc"] else []
    if m["unit"]:
        bits.append(f"[{m['unit']}]")
    if m["kind"] in (int, float):
        lo, hi = m["lo"], m["hi"]
        if lo is not None or hi is not None:
            rng = ("(" if m["lo_open"] else "[") + ("-inf" if lo is None else f"{lo:g}") + ", " \
                + ("inf" if hi is None else f"{hi:g}") + (")" if m["hi_open"] or hi is None
                                                          else "]")
            bits.append(f"range {rng}")
    return "  # " + " ".join(bits) if bits else ""


def _emit(lines: list[str], header: str, obj: Params, extra: dict[str, str] | None = None,
          note: str = "") -> None:
    lines.append("")
    if note:
        lines.extend(f"# {n}" for n in note.splitlines())
    lines.append(f"[{header}]")
    for k, v in (extra or {}).items():
        lines.append(f"{k} = {v}")
    for name in obj.field_names():
        value = getattr(obj, name)
        if isinstance(value, tuple) and value and isinstance(value[0], tuple):
            lines.append(f"{name} = [  {_comment(type(obj), name).strip()}")
            lines.extend(f"    {_fmt(list(row))}," for row in value)
            lines.append("]")
        else:
            lines.append(f"{name} = {_fmt(_plain(value))}{_comment(type(obj), name)}")


def _plain(v: Any) -> Any:
    return [_plain(x) for x in v] if isinstance(v, tuple) else v


def dumps(s: Scenario) -> str:
    """A complete, commented TOML document for ``s`` (``loads(dumps(s)) == s``)."""
    lines = [
        "# usvtrack scenario file. Every key is shown with its value, meaning, unit and allowed",
        "# range; equation numbers (n) are those of Jiang et al., Symmetry 2021, 13, 2208.",
        "# Run it with:  usvtrack run THIS.toml --out DIR",
        "",
        "[scenario]",
        f"name = {_fmt(s.name)}",
        f"description = {_fmt(s.description)}",
    ]
    _emit(lines, "vessel", s.vessel, note="Vessel (1)-(3), Table 1. The controller knows only "
          "m11, m22, m33.")
    _emit(lines, "target", s.target, note="Virtual target (9), constant velocities.")
    _emit(lines, "initial", s.initial, note="Initial state; R_e(0) must be < performance.b0.")
    _emit(lines, "disturbance", s.disturbance,
          note="tau_w = k_d [sin(omega t), cos(omega t), sin(omega t)]  (73)")
    _emit(lines, "performance", s.performance,
          note="b1(t) = (b0 - b_inf) exp(-l t) + b_inf  (15); R_e must stay < b1(t).")
    _emit(lines, "controller", s.controller,
          extra={"name": _fmt(s.controller_name) + "  # one of: " + ", ".join(CONTROLLERS)},
          note="Backstepping/DSC law (22)-(59) with adaptive laws (34)-(36), (57)-(59).")
    _emit(lines, "rbf", s.rbf, note="RBF network (7)-(8); only the scalar bounds beta_hat "
          "are learned (MLP).")
    kinds = ", ".join(QUANTIZERS)
    _emit(lines, "quantizer.u", s.quantizer_u,
          extra={"kind": _fmt(s.quantizer_u.kind) + f"  # one of: {kinds}"},
          note="Quantizer of the surge force tau_u (HLQ (4)-(6); 'none' takes no other key).")
    _emit(lines, "quantizer.r", s.quantizer_r,
          extra={"kind": _fmt(s.quantizer_r.kind) + f"  # one of: {kinds}"},
          note="Quantizer of the yaw moment tau_r.")
    _emit(lines, "actuator", s.actuator,
          note="Optional saturation of tau_u, tau_r before the quantizers (inf: off).")
    _emit(lines, "simulation", s.simulation,
          note="Sampled data: controller, quantizers, filters, estimates at Ts; zero-order "
          "hold; RK4 plant.")
    return "\n".join(lines) + "\n"
