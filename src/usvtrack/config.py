"""Scenarios: the complete, validated configuration of one run, assembled from components.

A scenario file has one table per part; each component table selects its component by name and
holds that component's parameters::

    [scenario]      name, description
    [vessel]        model = "paper" | "supply" | "cybership2" | "otter" and its parameters
    [reference]     kind = "target" and its parameters (the virtual target (9))
    [initial]       η(0), ν(0)
    [disturbance]   kind = "sinusoid" (73) | "none" | "current" | "gauss-markov" | "waves"
    [performance]   the prescribed bound b1(t) (15)
    [controller]    name = "paper" | "robust" | "adaptive-nn" | "pid-los" | "backstepping" |
                    "smc" | "open-loop" | "zigzag" and the law's parameters (the paper's laws:
                    their gains and the centres and widths of their RBF network (7)–(8))
    [quantizer.u]   kind = "hlq" | "log" | "none", delta, tau_min (surge force)
    [quantizer.r]   the same for the yaw moment
    [actuator]      kind = "saturation" | "rate-limit": limits before the quantizers (off in the
                    paper preset)
    [link]          kind = "ideal" | "lossy": delay and packet loss on the way to the thrusters
    [thruster]      kind = "ideal" | "thrust-lag" | "otter" | "cybership2": thrust dynamics,
                    propellers
    [simulation]    Ts, T, log_every, divergence_bound

Missing keys take the chosen component's defaults; unknown names and keys, wrong types and values
out of range are errors (:class:`~usvtrack.core.params.ConfigError`) naming the field, the value
and what is allowed. A component can also be named ``"package.module:Class"`` (see
``docs/components.md``). Files of earlier versions still load: a ``[target]`` table (0.1) is
``[reference] kind = "target"``, an ``[rbf]`` table (0.1, 0.2) holds the ``centres`` and
``widths`` of the law's network (ignored for a law that has none, as it always was).
"""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .control import CONTROLLERS, QUANTIZERS
from .control.funnel import PerformanceParams
from .control.rbf import PAPER_CENTRES, PAPER_WIDTHS, check_network
from .core.component import SLOTS, Component, Slot, component_of, set_example_scenario
from .core.params import ConfigError, Params, param, suggest
from .models.combined import CombinedParams, is_combination, params_from_table, select, switch
from .models.disturbance import SinusoidParams

__all__ = ["InitialState", "SimulationParams", "Scenario", "load_config", "loads", "dumps",
           "paper_scenario", "PRESETS", "preset", "SLOTS"]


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


#: the most control samples a run may have (T/Ts), documented and enforced from here
MAX_SAMPLES = 50_000_000


@dataclass(frozen=True)
class SimulationParams(Params):
    """Sampled-data simulation (docs/equations.md §9): controller at ``Ts``, zero-order hold,
    RK4 plant."""

    section = "simulation"
    Ts: float = param(0.001, lo=0.0, hi=1.0, lo_open=True, unit="s",
                      doc="control sample time = RK4 step")
    T: float = param(200.0, lo=0.0, lo_open=True, unit="s",
                     doc=f"horizon, at least Ts and at most {MAX_SAMPLES:.0e} samples (T/Ts)")
    log_every: int = param(1, lo=1, kind=int, doc="record every N-th control sample")
    divergence_bound: float = param(1e6, lo=0.0, lo_open=True,
                                    doc="a run is 'diverged' once |u|, |v|, |r| or |tau| exceed it")

    def validate(self) -> None:
        if self.T < self.Ts:
            raise ConfigError("simulation.T", self.T, f"must be >= simulation.Ts = {self.Ts:g}")
        if self.n_steps > MAX_SAMPLES:
            raise ConfigError("simulation.T", self.T,
                              f"must be at most {MAX_SAMPLES:.0e} samples of Ts = {self.Ts:g} "
                              f"(T <= {MAX_SAMPLES * self.Ts:g} s; got T/Ts = {self.n_steps})")

    @property
    def n_steps(self) -> int:
        """Number of RK4 steps ``N = round(T/Ts)``; samples are taken at ``k Ts``, k = 0 … N."""
        return int(round(self.T / self.Ts))


_SLOT = {s.attr: s for s in SLOTS}
_BY_TABLE = {s.table: s for s in SLOTS}
#: tables that hold one fixed parameter class
_PLAIN = {"initial": "initial", "performance": "performance", "simulation": "simulation"}
#: where the fixed tables go in a file: after the slot named, ``simulation`` last
_PLAIN_AFTER = {"reference": "initial", "disturbance": "performance"}
#: a file's parts in order: the slots of :data:`usvtrack.core.component.SLOTS` with the fixed
#: tables among them
_ORDER = tuple(a for slot in SLOTS for a in (slot.attr, _PLAIN_AFTER.get(slot.attr)) if a) + (
    "simulation",)
_SECTIONS = ("scenario",) + tuple(dict.fromkeys(
    t for a in _ORDER for t in ((_SLOT[a].table.split(".")[0],) if a in _SLOT else (a,))
    + (("target",) if a == "reference" else ()) + (("rbf",) if a == "controller" else ())))
#: the tables of earlier versions, read into today's: table -> where it went
_LEGACY = {"target": "reference", "rbf": "controller"}


def _default_params(slot: Slot):
    """The parameters of a slot's default component, with their defaults."""
    return lambda: slot.registry.get(slot.default).params_class()


def _with_slots(cls: type) -> type:
    """Give the class a field per slot of :data:`SLOTS` (before ``@dataclass`` sees it),
    defaulting to the slot's default component: the scenario's slots come from the one table."""
    for slot in SLOTS:
        cls.__annotations__[slot.attr] = "Params"
        setattr(cls, slot.attr, field(default_factory=_default_params(slot)))
    return cls


@dataclass(frozen=True)
@_with_slots
class Scenario:
    """One complete run configuration (all parts validated; see the module docstring).

    Besides the fields below, a field per component slot (:data:`SLOTS`: ``vessel``,
    ``reference``, ``disturbance``, ``controller``, ``quantizer_u``, ``quantizer_r``,
    ``actuator``, ``link``, ``thruster``) holds the parameter object of the chosen component,
    whose class names the component (:meth:`component`).
    """

    name: str = "custom"
    description: str = ""
    initial: InitialState = field(default_factory=InitialState)
    performance: PerformanceParams = field(default_factory=PerformanceParams)
    simulation: SimulationParams = field(default_factory=SimulationParams)

    def __post_init__(self) -> None:
        for slot in SLOTS:
            p = getattr(self, slot.attr)
            comp = vars(type(p)).get("component") if isinstance(p, Params) else None
            if comp is None or not issubclass(comp, slot.registry.base):
                raise ConfigError(slot.table, type(p).__name__,
                                  f"must be the parameters of a {slot.registry.kind} component "
                                  f"({', '.join(slot.registry.names())})")
        self.component("controller").period(self.controller, self)  # a whole number of Ts
        if self.component("controller").bounded and not self.R_e0 < self.b1_0:
            raise ConfigError(
                "performance.b0", self.b1_0,
                f"must be > R_e(0) = {self.R_e0:.6g} (initial distance to the target): "
                "(15) needs b1(0) > R_e(0)")

    def _unclaimed(self) -> Scenario:
        """This scenario, or, if it is named after a preset but differs from it, a copy
        renamed ``<preset>-modified`` with a description that says what was changed: applied
        where a file or a change is loaded (:meth:`from_dict`, :meth:`replace`,
        :meth:`set_all`), once."""
        ref = _preset_dict(self.name)
        if ref is None:
            return self
        mine = self.to_dict()
        del mine["scenario"]
        mine["simulation"]["log_every"] = ref["simulation"]["log_every"]  # records, no physics
        changed = list(changed_values(ref, mine))
        if not changed:
            return self
        shown = ", ".join(changed[:4]) + (f" and {len(changed) - 4} more"
                                          if len(changed) > 4 else "")
        return dataclasses.replace(self, name=f"{self.name}-modified",
                                   description=f"{self.name} with {shown} changed")

    @property
    def rbf(self) -> Params | None:
        """The law's RBF network (7)-(8), if it has one (the ``[rbf]`` table of 0.2)."""
        return getattr(self.controller, "rbf", None)

    def component(self, attr: str) -> type[Component]:
        """The component in slot ``attr`` (``"vessel"``, ``"controller"``, ``"quantizer_u"`` …)."""
        return component_of(getattr(self, attr))

    def component_name(self, attr: str) -> str | list[str]:
        """The name that selects the component of slot ``attr`` in TOML (the list of the parts'
        names for a combination)."""
        memo = self.__dict__.setdefault("_component_names", {})  # frozen: looked up once each
        if attr not in memo:
            comp = self.component(attr)
            memo[attr] = (list(comp.part_names) if is_combination(comp)
                          else _SLOT[attr].registry.name_of(comp))
        name = memo[attr]
        return list(name) if isinstance(name, list) else name

    @property
    def controller_name(self) -> str:
        """Name of the controller (``paper``, ``robust``, ``open-loop`` …)."""
        return self.component_name("controller")

    @property
    def target(self) -> Params:
        """The reference's parameters (the name of earlier versions)."""
        return self.reference

    @property
    def eta_d0(self) -> tuple[float, float, float]:
        """The reference's initial pose η_d(0)."""
        return self.component("reference").initial(self.reference)

    @property
    def R_e0(self) -> float:
        """Initial distance to the reference ``R_e(0)``."""
        x_d0, y_d0, _ = self.eta_d0
        return math.hypot(x_d0 - self.initial.x, y_d0 - self.initial.y)

    def command_limits(self) -> tuple[float | None, float | None]:
        """The largest ``|τ_u|`` and ``|τ_r|`` the vessel can be given, per channel: the
        actuator's limit where it is finite, else the thrusters' (:meth:`usvtrack.Thruster.
        force_limits`), else None (no limit)."""
        (u, _), (r, _) = self._limits()
        return u, r

    def command_limit_sources(self) -> tuple[str | None, str | None]:
        """Where each of :meth:`command_limits` comes from, per channel: ``"actuator limit"``,
        ``"thrusters '<name>'"``, or None (no limit)."""
        (_, u), (_, r) = self._limits()
        return u, r

    def _limits(self) -> tuple[tuple[float | None, str | None], ...]:
        act = self.actuator
        own = (getattr(act, "tau_u_max", math.inf), getattr(act, "tau_r_max", math.inf))
        thr = self.component("thruster").force_limits(self.thruster)
        out = []
        for i in (0, 1):
            if math.isfinite(own[i]):
                out.append((float(own[i]), "actuator limit"))
            elif thr is not None and math.isfinite(thr[i]):
                out.append((float(thr[i]), f"thrusters {self.component_name('thruster')!r}"))
            else:
                out.append((None, None))
        return tuple(out)

    @property
    def b1_0(self) -> float:
        """``b1(0) = b0``."""
        return self.performance.b0

    def replace(self, **changes: Any) -> Scenario:
        """A copy with some parts replaced (validated again; a preset's name changed away from
        it becomes ``<preset>-modified``)."""
        return dataclasses.replace(self, **changes)._unclaimed()

    def to_dict(self) -> dict[str, Any]:
        """Nested plain dict in the TOML layout."""
        out: dict[str, Any] = {"scenario": {"name": self.name, "description": self.description}}
        for slot in SLOTS:
            table = {slot.registry.key: self.component_name(slot.attr),
                     **getattr(self, slot.attr).to_dict()}
            if slot.table.startswith("quantizer."):
                out.setdefault("quantizer", {})[slot.table.split(".")[1]] = table
            else:
                out[slot.table] = table
        for attr in _PLAIN:
            out[attr] = getattr(self, attr).to_dict()
        return {k: out[k] for k in _SECTIONS if k in out}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Scenario:
        """Build from the TOML layout; every field validated, unknown keys rejected."""
        if not isinstance(data, dict):
            raise ConfigError("(file)", data, "must be a TOML document of tables")
        for key in data:
            if key not in _SECTIONS:
                raise ConfigError(key, data[key], "unknown section" + suggest(key, _SECTIONS)
                                  + f"; allowed: {', '.join(_SECTIONS)}")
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
        data = _legacy_tables(data)
        quant = _table(data, "quantizer")
        for key in quant:
            if key not in ("u", "r"):
                raise ConfigError(f"quantizer.{key}", quant[key],
                                  "unknown key; allowed: u (surge force), r (yaw moment)")
        parts: dict[str, Any] = {}
        for slot in SLOTS:
            if slot.table.startswith("quantizer."):
                table = _table(quant, slot.table.split(".")[1], slot.table)
            else:
                table = _table(data, slot.table)
            parts[slot.attr] = _component_params(slot, table)
        for attr, section in _PLAIN.items():
            parts[attr] = _PLAIN_CLASSES[attr].from_dict(_table(data, section))
        return cls(name=name, description=desc, **parts)._unclaimed()

    def set(self, path: str, value: Any) -> Scenario:
        """A copy with the field at dotted ``path`` set (``disturbance.k_d``,
        ``quantizer.u.delta``, ``vessel.model`` …), validated; selecting another controller,
        quantizer, actuator or disturbance keeps the parameters the two share (another vessel
        or reference starts from its own defaults)."""
        return self.set_all([(path, value)])

    def set_all(self, changes: list[tuple[str, Any]]) -> Scenario:
        """:meth:`set` for several dotted paths at once (in order; each part built once)."""
        return self._set_all(changes)._unclaimed()

    def _set_all(self, changes: list[tuple[str, Any]]) -> Scenario:
        """:meth:`set_all` without the renaming (presets are built with it)."""
        s = self
        grouped: dict[str, dict[str, Any]] = {}
        for path, value in changes:
            attr, key, select = s._locate(path, value)
            if select is not None:  # another component: switch now, in order
                s = s._with(grouped)
                grouped = {}
                s = dataclasses.replace(
                    s, **{attr: _switched(getattr(s, attr), select, _SLOT[attr])})
            else:
                grouped.setdefault(attr, {})[key] = value
        return s._with(grouped)

    def _with(self, grouped: dict[str, dict[str, Any]]) -> Scenario:
        if not grouped:
            return self
        return dataclasses.replace(self, **{attr: getattr(self, attr).replace(**kv)
                                            for attr, kv in grouped.items()})

    def field_meta(self, path: str, value: Any = 0.0) -> dict[str, Any]:
        """The metadata (range, unit, kind: :func:`usvtrack.core.params.param`) of the field at
        dotted ``path`` (``value``: what an error about the path names)."""
        attr, key, _ = self._locate(path, value)
        return type(getattr(self, attr)).field_meta(key)

    def _locate(self, path: str, value: Any) -> tuple[str, str, type[Component] | None]:
        """``(attribute, key, component to switch to or None)`` of a dotted path."""
        table, _, key = path.rpartition(".")
        table = _LEGACY.get(table, table)
        head, _, part = table.partition(".")
        if table not in _BY_TABLE and head in _BY_TABLE:  # a part of a combination
            table, key = head, f"{part}.{key}"
        if table in _BY_TABLE:
            slot = _BY_TABLE[table]
            if key == slot.registry.key:
                return slot.attr, key, _selected(slot, value, path)
            attr, what = slot.attr, f"{slot.registry.kind} {self.component_name(slot.attr)!r}"
        elif table in _PLAIN:
            attr, what = table, table
        elif "." in path:
            known = sorted(set(_BY_TABLE) | set(_PLAIN))
            raise ConfigError(path, value, f"unknown section {table!r}" + suggest(table, known)
                              + f"; a dotted path begins with one of: {', '.join(known)}")
        else:
            raise ConfigError(path, value, "must be a dotted config path such as "
                              "disturbance.k_d, initial.x or quantizer.u.delta")
        names = type(getattr(self, attr)).field_names()
        if key not in names:
            raise ConfigError(path, value, f"unknown field of {what}" + suggest(key, names)
                              + f"; fields: {', '.join(names)}")
        return attr, key, None



#: the scenario a component's example parameters are checked in (default parts)
_EXAMPLE: list[Scenario] = []


def _example_of(cls: type[Component]) -> tuple[Params, Scenario]:
    """A component's example parameters and the scenario (the defaults) they are checked in
    (:meth:`usvtrack.core.component.Component.check_contract`)."""
    if not _EXAMPLE:
        _EXAMPLE.append(Scenario())
    return cls.example(), _EXAMPLE[0]


set_example_scenario(_example_of)

_PLAIN_CLASSES: dict[str, type[Params]] = {"initial": InitialState,
                                           "performance": PerformanceParams,
                                           "simulation": SimulationParams}


def _legacy_tables(data: dict[str, Any]) -> dict[str, Any]:
    """Files of earlier versions: ``[target]`` (0.1) is ``[reference] kind = "target"``; the
    keys of ``[rbf]`` (0.1, 0.2: a table of every scenario) go to the law's own network, and
    are dropped for a law that has none (they never acted on one)."""
    data = dict(data)
    if "target" in data:
        if "reference" in data:
            raise ConfigError("target", data["target"],
                              "give either [reference] or the older [target], not both")
        data["reference"] = {"kind": "target", **_table(data, "target")}
        del data["target"]
    if "rbf" in data:
        rbf = _table(data, "rbf")
        ctrl = dict(_table(data, "controller"))
        for key in rbf:
            if key not in ("centres", "widths"):
                raise ConfigError(f"rbf.{key}", rbf[key],
                                  "unknown key; allowed keys: centres, widths")
        check_network(rbf.get("centres", PAPER_CENTRES), rbf.get("widths", PAPER_WIDTHS), "rbf")
        law = _SLOT["controller"].registry.get(ctrl.get("name", _SLOT["controller"].default),
                                               "controller.name")
        if {"centres", "widths"} <= set(law.params_class.field_names()):
            for key, value in rbf.items():
                if key in ctrl:
                    raise ConfigError(f"rbf.{key}", value, f"give either controller.{key} or "
                                      "the older [rbf] table, not both")
                ctrl[key] = value
            data["controller"] = ctrl
        del data["rbf"]
    return data


def _component_params(slot: Slot, table: dict[str, Any]) -> Params:
    table = dict(table)
    name = table.pop(slot.registry.key, slot.default)
    if isinstance(name, list) and slot.combinable:
        return params_from_table(slot.registry, name, table, slot.table)
    comp = slot.registry.get(name, f"{slot.table}.{slot.registry.key}")
    _foreign_keys(slot, name, comp, table)
    return comp.params_class.from_dict(table, slot.table)


def _foreign_keys(slot: Slot, name: str, comp: type[Component], table: dict[str, Any]) -> None:
    """Refuse, in one message, every key of ``table`` that ``comp`` does not take when there
    are several or one belongs to another component of the slot (a table left from the
    component selected before): what must change, all at once."""
    own = comp.params_class.field_names()
    unknown = [k for k in table if k not in own]
    owners = {k: [n for n in slot.registry.names() if n != name
                  and k in slot.registry.get(n).params_class.field_names()] for k in unknown}
    if not unknown or (len(unknown) == 1 and not owners[unknown[0]]):
        return  # none, or one mistyped key: from_dict names it with the nearest one
    others = sorted({n for ns in owners.values() for n in ns},
                    key=lambda n: -sum(n in ns for ns in owners.values()))
    whose = (f" (parameters of {slot.registry.kind} {others[0]!r}" + (
        " and others" if len(others) > 1 else "") + ")") if others else ""
    raise ConfigError(f"{slot.table}.{unknown[0]}", table[unknown[0]],
                      f"unknown key{'s' if len(unknown) > 1 else ''} of {slot.registry.kind} "
                      f"{name!r}: remove {', '.join(unknown)}{whose}; allowed keys: "
                      f"{', '.join(own) or 'none'}")


def _selected(slot: Slot, name: Any, path: str) -> type[Component]:
    """The component a name (or, in a combinable slot, a list of names) selects."""
    if isinstance(name, (list, tuple)) and slot.combinable:
        return select(slot.registry, name, path)
    return slot.registry.get(name, path)


def _switched(old: Params, new: type[Component], slot: Slot) -> Params:
    """The parameters of ``new`` selected in place of ``old``: the fields the two share are
    kept (not for vessels and references); a combination's parts keep their own."""
    if is_combination(new) or isinstance(old, CombinedParams):
        return switch(old, new)
    cls = new.params_class
    keep = {k: v for k, v in old.to_dict().items()
            if k in cls.field_names() and slot.keep_shared}
    try:
        return cls.from_dict(keep, slot.table)
    except ConfigError:  # a shared name of another kind (open-loop's scalar tau_u, replay's list)
        return cls.from_dict({k: v for k, v in keep.items() if _valid(cls, k, v)}, slot.table)


def _valid(cls: type[Params], key: str, value: Any) -> bool:
    """Whether ``cls`` takes ``value`` for its field ``key`` (the other fields at defaults)."""
    try:
        cls.from_dict({key: value})
    except ConfigError:
        return False
    return True


def _table(data: dict[str, Any], key: str, path: str | None = None) -> dict[str, Any]:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise ConfigError(path or key, value, "must be a table")
    return value


def loads(text: str, source: str = "<toml>") -> Scenario:
    """Parse and validate a scenario from TOML text (``source`` names it in errors)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError("(file)", source, f"is not valid TOML: {exc}") from None
    return Scenario.from_dict(data)


def load_config(path: str | Path) -> Scenario:
    """Load and validate a scenario file (or a preset name such as ``"paper-II"``).

    Raises
    ------
    ConfigError
        With a one-line message naming the field, the value and what is allowed.

    Examples
    --------
    >>> import usvtrack
    >>> usvtrack.load_config("paper-III").initial.x
    -10.0
    >>> usvtrack.loads("[disturbance]\\nk_d = -1.0\\n")
    Traceback (most recent call last):
    ...
    usvtrack.core.params.ConfigError: disturbance.k_d = -1.0: must be a number >= 0
    """
    p = Path(path)
    if not p.exists() and str(path) in PRESETS:
        return preset(str(path))
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError("(file)", str(path), "no such file" + suggest(str(path), PRESETS)
                          + " (nor a preset: " + ", ".join(PRESETS) + ")") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError("(file)", str(path), f"cannot be read: {exc}") from None
    return loads(text, str(path))


# ---------------------------------------------------------------------------------------------
# presets
# ---------------------------------------------------------------------------------------------
_PAPER = {  # docs/equations.md §8: η(0) and k_d per scenario; ν(0) = 0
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

    Examples
    --------
    >>> import usvtrack
    >>> s = usvtrack.paper_scenario("II")
    >>> s.name, s.disturbance.k_d, s.controller_name
    ('paper-II', 0.04, 'paper')
    >>> usvtrack.paper_scenario("I", quantizer="none").component_name("quantizer_u")
    'none'
    """
    key = which.removeprefix("paper-").removeprefix("robust-")
    if which.startswith("robust-"):
        controller = "robust"
    if key not in _PAPER:
        raise ConfigError("scenario", which, "must be one of I, II, III, IV (or paper-I …)")
    if quantizer not in QUANTIZERS:
        raise ConfigError("quantizer", quantizer, f"must be one of {', '.join(QUANTIZERS)}")
    if controller not in ("paper", "robust"):
        raise ConfigError("controller", controller, "must be one of paper, robust")
    x0, y0, k_d = _PAPER[key]
    suffix = "" if quantizer == "hlq" else f"-{quantizer}"
    qcls = QUANTIZERS.get(quantizer).params_class
    return Scenario(
        name=f"{controller}-{key}{suffix}",
        description=(f"Jiang et al. (2021) Scenario {key}: eta(0) = [{x0:g}, {y0:g}, 0.45], "
                     f"nu(0) = 0, k_d = {k_d:g}; quantizer: {quantizer}; controller: "
                     f"{controller}"),
        initial=InitialState(x=x0, y=y0, psi=0.45),
        disturbance=SinusoidParams(k_d=k_d),
        controller=CONTROLLERS.get(controller).params_class(),
        quantizer_u=qcls(),
        quantizer_r=qcls(),
    )


_PRESET_NAME = re.compile(r"^(paper|robust|supply)-(I|II|III|IV)(?:-(log|none))?$")
_preset_dicts: dict[str, dict[str, Any]] = {}


def _preset_dict(name: str) -> dict[str, Any] | None:
    """The tables of the preset called ``name`` (``paper-II``, ``robust-I-log``, ``cs2-circle``
    …), or None."""
    m = _PRESET_NAME.match(name)
    world = name in _WORLD
    if (m is None and not world) or (m and m.group(1) == "supply" and m.group(3)):
        return None
    if name not in _preset_dicts:  # presets are built without renaming: no recursion
        d = (preset(name) if world or m.group(1) == "supply" else paper_scenario(
            m.group(2), quantizer=m.group(3) or "hlq", controller=m.group(1))).to_dict()
        del d["scenario"]
        _preset_dicts[name] = d
    return _preset_dicts[name]


def changed_values(a: dict[str, Any], b: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """The dotted paths whose values differ between two nested dicts (a scenario's
    :meth:`Scenario.to_dict`), each with its value in ``b`` (None where ``b`` has none)."""
    out: dict[str, Any] = {}
    for k in dict.fromkeys([*a, *b]):
        x, y = a.get(k), b.get(k)
        path = f"{prefix}{k}"
        if isinstance(x, dict) and isinstance(y, dict):
            out.update(changed_values(x, y, path + "."))
        elif x != y:
            out[path] = y
    return out


def _cs2_circle() -> list[tuple[str, Any]]:
    return [("vessel.model", "cybership2"), ("reference.kind", "circle"), ("reference.xc", 0.0),
            ("reference.yc", 5.0), ("reference.R", 5.0), ("reference.U", 0.2),
            ("disturbance.kind", "none"), ("thruster.kind", "cybership2")]


def _cs2_lemniscate_current() -> list[tuple[str, Any]]:
    return [("vessel.model", "cybership2"), ("reference.kind", "lemniscate"),
            ("reference.a", 10.0), ("reference.T_p", 300.0), ("disturbance.kind", "current"),
            ("disturbance.V", 0.05), ("disturbance.beta", math.pi / 4),
            ("thruster.kind", "cybership2")]


def _otter_waypoints_gauss_markov() -> list[tuple[str, Any]]:
    return [("vessel.model", "otter"), ("reference.kind", "waypoints"),
            ("reference.points", [[0.0, 0.0], [60.0, 0.0], [60.0, 40.0], [0.0, 40.0]]),
            ("reference.corner_radius", 8.0), ("reference.U", 1.5),
            ("disturbance.kind", "gauss-markov"), ("disturbance.sigma_u", 5.0),
            ("disturbance.sigma_v", 5.0), ("disturbance.sigma_r", 2.0),
            ("disturbance.seed", 2026), ("thruster.kind", "otter")]


#: presets beyond the paper: name -> (description, changes to the paper-I preset, start offset
#: from the reference's initial point (dx, dy), T, b0, b_inf)
_WORLD: dict[str, tuple[str, Any, tuple[float, float], float, float, float]] = {
    "cs2-circle": ("CyberShip II on a 5 m circle at 0.2 m/s, no disturbance, its propellers "
                   "with their limits, the paper's law and gains",
                   _cs2_circle, (-1.0, -1.0), 300.0, 5.0, 0.1),
    "cs2-lemniscate-current": ("CyberShip II on a 20 m figure-eight (period 300 s) in a "
                               "0.05 m/s current, its propellers with their limits, the "
                               "paper's law and gains",
                               _cs2_lemniscate_current, (-1.0, -1.0), 300.0, 5.0, 0.1),
    "otter-waypoints-gauss-markov": ("Otter on a 60 m x 40 m waypoint route at 1.5 m/s "
                                     "through Gauss-Markov forces, its two propellers with "
                                     "their limits, the paper's law and gains",
                                     _otter_waypoints_gauss_markov, (-2.0, -2.0), 200.0, 10.0,
                                     0.5),
}

PRESETS: tuple[str, ...] = (tuple(f"paper-{k}" for k in _PAPER)
                            + tuple(f"robust-{k}" for k in _PAPER)
                            + tuple(f"supply-{k}" for k in _PAPER) + tuple(_WORLD))


def _world_preset(name: str) -> Scenario:
    """A preset beyond the paper: the paper-I scenario's law, gains and quantizers, with the
    vessel, reference and disturbance changed, the vessel starting beside the reference's
    initial point on its initial heading, and a bound that starts and ends where it is
    feasible for the vessel's size."""
    desc, changes, (dx, dy), T, b0, b_inf = _WORLD[name]
    s = paper_scenario("I")._set_all(changes())
    x_d, y_d, psi_d = s.eta_d0
    return dataclasses.replace(s, name=name, description=desc,
                               initial=s.initial.replace(x=x_d + dx, y=y_d + dy, psi=psi_d),
                               performance=s.performance.replace(b0=b0, b_inf=b_inf),
                               simulation=s.simulation.replace(T=T))


def preset(name: str) -> Scenario:
    """A named preset (see :data:`PRESETS`): the paper's four scenarios under the paper's law
    (``paper-I`` …) and the robust variant (``robust-I`` …), and on the ``supply`` vessel — the
    paper's vessel with its off-diagonal terms restored — under the paper's law unchanged
    (``supply-I`` …)."""
    if name not in PRESETS:
        raise ConfigError("preset", name, f"unknown preset; known: {', '.join(PRESETS)}")
    if name in _WORLD:
        return _world_preset(name)
    if name.startswith("supply-"):
        s = paper_scenario(name.removeprefix("supply-"))._set_all([("vessel.model", "supply")])
        key = name.removeprefix("supply-")
        return dataclasses.replace(s, name=name, description=(
            f"Scenario {key} of Jiang et al. (2021) on the supply vessel (m23 = -0.0744, d23, "
            "d32 restored), the paper's law unchanged (it assumes the diagonal model)"))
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


def _defaults_of(obj: Params) -> Params | None:
    """The parameter object's class defaults (None if its defaults cannot stand alone)."""
    try:
        return type(obj)()
    except (ConfigError, TypeError):
        return None


def _emit(lines: list[str], header: str, obj: Params, extra: dict[str, str] | None = None,
          note: str = "", minimal: bool = False) -> None:
    lines.append("")
    if note:
        lines.extend(f"# {n}" for n in note.splitlines())
    lines.append(f"[{header}]")
    for k, v in (extra or {}).items():
        lines.append(f"{k} = {v}")
    default = _defaults_of(obj) if minimal else None
    for name in () if isinstance(obj, CombinedParams) else obj.field_names():
        value = getattr(obj, name)
        off = "# " if default is not None and getattr(default, name) == value else ""
        if isinstance(value, tuple) and value and isinstance(value[0], tuple):
            lines.append(f"{off}{name} = [  {_comment(type(obj), name).strip()}")
            lines.extend(f"{off}    {_fmt(list(row))}," for row in value)
            lines.append(f"{off}]")
        else:
            lines.append(f"{off}{name} = {_fmt(_plain(value))}{_comment(type(obj), name)}")


def _plain(v: Any) -> Any:
    return [_plain(x) for x in v] if isinstance(v, tuple) else v


def _emit_parts(lines: list[str], table: str, obj: CombinedParams, minimal: bool) -> None:
    """The sub-tables of a combination's parts, ``[disturbance.<kind>]``."""
    for name, part in obj.subtables().items():
        comp = component_of(part)
        key = name if re.fullmatch(r"[A-Za-z0-9_-]+", name) else _fmt(name)
        _emit(lines, f"{table}.{key}", part, note=f"Part {name} of the combination: "
              f"{comp.description} [{comp.source}]", minimal=minimal)


def _names(slot: Slot) -> str:
    return ", ".join(slot.registry.names()) + " (or package.module:Class)"


def dumps(s: Scenario, minimal: bool = False) -> str:
    """A complete, commented TOML document for ``s`` (``loads(dumps(s)) == s``).

    With ``minimal``, a key whose value is its component's default is written commented out:
    the file still shows every key, but selecting another component in a table then gives that
    component's own defaults for the keys left alone.
    """
    lines = [
        "# usvtrack scenario file. Every key is shown with its value, meaning, unit and allowed",
        "# range; equation numbers (n) are those of Jiang et al., Symmetry 2021, 13, 2208.",
        *(["# Keys at their component's default are commented out (`# key = value`): select",
           "# another component in a table and the keys left alone take its defaults."]
          if minimal else []),
        "# Run it with:  usvtrack run THIS.toml --out DIR",
        "",
        "[scenario]",
        f"name = {_fmt(s.name)}",
        f"description = {_fmt(s.description)}",
    ]
    plain_notes = {
        "initial": "Initial state; R_e(0) must be < performance.b0.",
        "performance": "b1(t) = (b0 - b_inf) exp(-l t) + b_inf  (15); R_e must stay < b1(t): "
                       "the requirement every law is judged against (a law that enforces it "
                       "ends the run there).",
        "simulation": "Sampled data: controller, quantizers, filters, estimates at Ts; "
                      "zero-order hold; RK4 plant.",
    }
    for attr in _ORDER:
        if attr in _SLOT:
            slot = _SLOT[attr]
            comp = s.component(attr)
            note = f"{slot.note}\n{comp.name}: {comp.description} [{comp.source}]"
            obj = getattr(s, attr)
            _emit(lines, slot.table, obj, note=note, minimal=minimal, extra={
                slot.registry.key: _fmt(s.component_name(attr)) + f"  # one of: {_names(slot)}"})
            if isinstance(obj, CombinedParams):
                _emit_parts(lines, slot.table, obj, minimal)
        else:
            _emit(lines, attr, getattr(s, attr), note=plain_notes[attr], minimal=minimal)
    return "\n".join(lines) + "\n"
