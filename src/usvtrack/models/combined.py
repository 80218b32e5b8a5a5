"""Several components of one kind in one slot: disturbances add, sensors chain.

``[disturbance] kind = ["current", "gauss-markov"]`` (or ``[sensor] kind = [...]``) selects the
combination of two or more distinct registered components of the slot's kind (plug-ins
included); each part's parameters go in the sub-table named by the part
(``[disturbance.current] V = 0.2``), missing keys taking the part's defaults. Which slots take
a list is the slot table's ``combinable`` (:data:`usvtrack.core.component.SLOTS`). The combined
kernels call the parts' own kernels.

Disturbances (:class:`CombinedDisturbance`):

* the state is the flat concatenation of the parts' states, in the order of ``kind``; each
  part's ``update`` runs once per sample on its own slice;
* at every RK4 stage the forces ``(τ_wu, τ_wv, τ_wr)`` are the sum of the parts' forces (left to
  right), and the earth-frame current ``(V_cx, V_cy)`` the sum of the currents of the parts
  that have one; ``w`` is a 5-tuple if any part has a current, else a 3-tuple.

Sensors (:class:`CombinedSensor`), a chain:

* each part measures what the part before it returned (the first the true state), so the law
  reads the last part's ``eta_m``: ``["gnss", "my_compass:Compass"]`` takes the GNSS fixes and
  then a plug-in's heading; a part with zero noise passes its input through;
* the state is the tuple of the parts' states (a sensor's state is not recorded);
* the signals are :data:`usvtrack.core.component.MEASURED` (the chain's output) followed by
  each part's own signals beyond the measured state, prefixed by the part where two collide.

Numba caches a function per source file and cannot cache one handed in as an argument, so each
combination of parts gets its own module of kernels, generated once into
``<cache>/combinations/<kind>s/combined_<key>.py`` (``key`` hashes the generated text — the
parts' kernels by module and name — and every source those use) and imported from there, as
:mod:`usvtrack.sim.compose` does for the loops.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any, ClassVar

import numpy as np

from ..core.component import MEASURED, REGISTRIES, Component, Disturbance, Registry, Sensor
from ..core.jit import generated_module
from ..core.params import ConfigError, Params
from .current import Current

__all__ = ["CombinedParams", "Combined", "CombinedDisturbance", "CombinedSensor", "combine",
           "select", "params_from_table", "switch", "is_combination"]

FORCES = Disturbance.signal_names
FORCES_AND_CURRENT = Current.signal_names
#: the combination of each tuple of part components seen by this process
_combinations: dict[tuple[type[Component], ...], type[Combined]] = {}


@dataclass(frozen=True)
class CombinedParams(Params):
    """The parameters of a combination: one parameter object per part, in the order of
    ``kind``. Dotted keys set a part's field (``"current.V"``); ``"seed"`` sets the seed of every
    part that has one. ``section`` is the slot's table (``disturbance``, ``sensor``)."""

    section = "disturbance"
    #: the parameter objects of the parts (empty: every part's defaults)
    parts: tuple[Params, ...] = field(default=())
    component: ClassVar[type[Combined]]

    def __post_init__(self) -> None:
        comp = vars(type(self)).get("component")
        if comp is None:
            raise TypeError("CombinedParams belongs to a combination: use combine(parts)")
        parts = tuple(self.parts) or tuple(c.params_class() for c in comp.parts)
        if len(parts) != len(comp.parts) or any(
                vars(type(p)).get("component") is not c
                for p, c in zip(parts, comp.parts, strict=False)):
            raise ConfigError(self.section, parts, "must be the parameters of the parts "
                              + ", ".join(comp.part_names) + ", in that order")
        object.__setattr__(self, "parts", parts)

    def __reduce__(self):  # the class is made per combination: rebuild it by its parts
        return _rebuild, (type(self).component.parts, self.parts)

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """The dotted keys of the parts' fields (``"current.V"`` …) and ``"seed"`` if a part has
        a seed."""
        comp = vars(cls).get("component")
        if comp is None:
            return ()
        names = tuple(f"{n}.{f}" for n, c in zip(comp.part_names, comp.parts, strict=True)
                      for f in c.params_class.field_names())
        return names + (("seed",) if _seeded(comp) else ())

    @classmethod
    def field_meta(cls, name: str) -> dict[str, Any]:
        """Metadata of a part's field by its dotted key (``"seed"``: of the first seeded
        part)."""
        comp = vars(cls).get("component")
        if comp is None or name not in cls.field_names():
            raise KeyError(name)
        if name == "seed":
            return comp.parts[_seeded(comp)[0]].params_class.field_meta("seed")
        part, _, key = name.rpartition(".")
        return comp.parts[comp.part_names.index(part)].params_class.field_meta(key)

    def replace(self, **changes: Any) -> CombinedParams:
        """A copy with parts' fields changed by dotted key (``"current.V"``; ``"seed"`` sets every
        seeded part's seed), validated."""
        comp = type(self).component
        if set(changes) == {"parts"}:
            return type(self)(parts=tuple(changes["parts"]))
        per_part: list[dict[str, Any]] = [{} for _ in comp.parts]
        for key, value in changes.items():
            for i, name in self._targets(key, value):
                per_part[i][name] = value
        parts = tuple(_in_part(self.section, f"{self.section}.{n}",
                               lambda p=p, kv=kv: p.replace(**kv)) if kv else p
                      for n, p, kv in zip(comp.part_names, self.parts, per_part, strict=True))
        return type(self)(parts=parts)

    def _targets(self, key: str, value: Any) -> list[tuple[int, str]]:
        """``(part index, field)`` pairs a dotted key sets."""
        comp = type(self).component
        if key not in self.field_names():
            raise ConfigError(f"{self.section}.{key}", value, "unknown field of the "
                              f"combination; fields: {', '.join(self.field_names())}")
        if key == "seed":
            return [(i, "seed") for i in _seeded(comp)]
        part, _, name = key.rpartition(".")
        return [(comp.part_names.index(part), name)]

    def to_dict(self) -> dict[str, Any]:
        """The parts' tables by part name (the sub-tables ``[<section>.<kind>]``)."""
        return {n: p.to_dict() for n, p in zip(type(self).component.part_names, self.parts,
                                               strict=True)}

    def subtables(self) -> dict[str, Params]:
        """The parts' parameter objects by part name."""
        return dict(zip(type(self).component.part_names, self.parts, strict=True))

    def kernel_params(self) -> tuple:
        """The parts' kernel parameters, a tuple per part (without a scenario)."""
        return type(self).component.kernel_params(self, None)


class Combined:
    """What every combination is, whatever its kind: its parts, its parameters (one object per
    part) and its kernels generated from the parts' (one subclass per combination, made by
    :func:`combine`; the kind's flavour below says how the parts' kernels combine)."""

    params_class: ClassVar[type[CombinedParams]] = CombinedParams
    #: the part components and the names that select them, in order
    parts: ClassVar[tuple[type[Component], ...]] = ()
    part_names: ClassVar[tuple[str, ...]] = ()

    @classmethod
    def kernel_params(cls, params: Params, scenario: Any) -> tuple:
        """The tuple of the parts' kernel parameters, each from its own component (so that a
        part that takes values from the scenario still does)."""
        return tuple(c.kernel_params(p, scenario)
                     for c, p in zip(cls.parts, params.parts, strict=True))

    @classmethod
    def example(cls) -> Params:
        """Every part's own example."""
        return cls.params_class(parts=tuple(c.example() for c in cls.parts))

    # the kind's flavour ---------------------------------------------------------------------
    @classmethod
    def refuse(cls, parts: tuple, names: tuple[str, ...]) -> None:
        """Raise ConfigError if ``parts`` cannot be combined."""

    @classmethod
    def declared(cls, parts: tuple, names: tuple[str, ...]) -> dict[str, Any]:
        """The combination's ``description``, ``state_names`` and ``signal_names``."""
        raise NotImplementedError


class CombinedDisturbance(Combined, Disturbance):
    """Several disturbances at once: their forces and currents add (the module docstring)."""

    name = "combined"
    description = "the sum of several disturbances' forces and currents"
    source = "usvtrack.models.combined"

    @classmethod
    def refuse(cls, parts, names) -> None:
        for n, c in zip(names, parts, strict=True):
            if c.signal_names not in (FORCES, FORCES_AND_CURRENT):
                raise ConfigError("disturbance.kind", n, "cannot be combined: its signals must "
                                  f"be {', '.join(FORCES)} (and "
                                  f"{', '.join(FORCES_AND_CURRENT[3:])})")

    @classmethod
    def declared(cls, parts, names) -> dict[str, Any]:
        return {"description": "the forces and currents of " + ", ".join(names) + " added",
                "state_names": _prefixed(parts, names, [c.state_names for c in parts],
                                         FORCES_AND_CURRENT, "state"),
                "signal_names": FORCES_AND_CURRENT if _currents(parts) else FORCES}


class CombinedSensor(Combined, Sensor):
    """Several sensors in a chain: each measures what the one before it returned (the module
    docstring)."""

    name = "chained"
    description = "several sensors, each measuring what the one before it returned"
    source = "usvtrack.models.combined"

    @classmethod
    def declared(cls, parts, names) -> dict[str, Any]:
        return {"description": "the sensors " + ", ".join(names) + " in a chain (each measures "
                               "what the one before returned)",
                "signal_names": MEASURED + _prefixed(parts, names,
                                                     [_own_signals(c) for c in parts],
                                                     MEASURED, "signal")}

    @classmethod
    def kernel_params(cls, params: Params, scenario: Any) -> tuple:
        """The parts' kernel parameters, each part after the first drawing from its seed mixed
        with its place in the chain (:func:`chain_seed`): the built-in sensors draw from one
        salted stream per channel, so two parts with one seed would otherwise add the same
        noise twice."""
        return tuple(c.kernel_params(_reseeded(p, i), scenario)
                     for i, (c, p) in enumerate(zip(cls.parts, params.parts, strict=True)))


def is_combination(comp: type) -> bool:
    """Whether ``comp`` is a combination (of disturbances, of sensors)."""
    return isinstance(comp, type) and issubclass(comp, Combined)


def chain_seed(seed: int, place: int) -> int:
    """The seed a sensor at ``place`` (0 = first) of a chain draws from, given its own:
    ``seed`` itself first, then a 63-bit number of ``(seed, place)`` (numpy's
    ``SeedSequence``)."""
    if place == 0:
        return seed
    state = np.random.SeedSequence([seed, place]).generate_state(1, np.uint64)[0]
    return int(state) & (2**63 - 1)


def _reseeded(p: Params, place: int) -> Params:
    """``p`` with its seed for ``place`` in a chain (:func:`chain_seed`), if it has one."""
    if place == 0 or "seed" not in p.field_names():
        return p
    return p.replace(seed=chain_seed(p.seed, place))


def _seeded(comp: type[Combined]) -> list[int]:
    return [i for i, c in enumerate(comp.parts) if "seed" in c.params_class.field_names()]


def _in_part(section: str, prefix: str, make):
    """``make()``, with a ConfigError's ``<section>.`` path moved under ``prefix``."""
    try:
        return make()
    except ConfigError as exc:
        path = exc.path
        if path.startswith(section + ".") and not path.startswith(prefix + "."):
            path = prefix + path[len(section):]
        raise ConfigError(path, exc.value, exc.allowed) from None


def _rebuild(parts: tuple[type[Component], ...], params: tuple[Params, ...]) -> CombinedParams:
    return combine(parts).params_class(parts=params)


# ---------------------------------------------------------------------------------------------
# selection (TOML, dotted paths)
# ---------------------------------------------------------------------------------------------
def _allowed(registry: Registry) -> str:
    return (f"a list of two or more distinct {registry.kind} kinds; known: "
            + ", ".join(registry.names()) + " (or 'package.module:Class')")


def select(registry: Registry, names: Any, path: str) -> type[Combined]:
    """The combination a list of names selects.

    Parameters
    ----------
    registry : Registry
        The kind's registry (names of plug-ins and ``"package.module:Class"`` included).
    names : list of str
        Two or more names of different components, in the order of the combination.
    path : str
        The dotted field named in errors (``disturbance.kind``).

    Raises
    ------
    ConfigError
        For fewer than two names, an unknown one, or the same kind twice.
    """
    if not isinstance(names, (list, tuple)) or len(names) < 2:
        raise ConfigError(path, names, f"must be a kind or {_allowed(registry)}")
    parts = tuple(registry.get(n, path) for n in names)
    for n, c in zip(names, parts, strict=True):
        if parts.count(c) > 1:
            raise ConfigError(path, list(names), f"names {n!r} twice: must be "
                              f"{_allowed(registry)}")
        if is_combination(c):
            raise ConfigError(path, list(names), f"{n!r} is itself a combination: must be "
                              f"{_allowed(registry)}")
    return combine(parts)


def params_from_table(registry: Registry, names: Any, table: dict[str, Any],
                      path: str) -> CombinedParams:
    """A combination's parameters from its TOML table.

    Parameters
    ----------
    registry, names
        As for :func:`select`.
    table : dict
        The table without its ``kind``: a sub-table per part, named as in ``names`` (missing
        ones and missing keys: the part's defaults); no other keys.
    path : str
        The table's name in errors (``disturbance``).
    """
    comp = select(registry, names, f"{path}.{registry.key}")
    for key, value in table.items():
        if key not in names:
            raise ConfigError(f"{path}.{key}", value, "unknown key beside a list of kinds: each "
                              f"part's parameters go in its sub-table [{path}.<kind>]; allowed "
                              f"keys: {registry.key}, {', '.join(names)}")
    parts = tuple(c.params_class.from_dict(table.get(n, {}), f"{path}.{n}")
                  for n, c in zip(names, comp.parts, strict=True))
    return comp.params_class(parts=parts)


def switch(old: Params, new: type[Component]) -> Params:
    """The parameters of ``new`` selected in place of ``old`` where either is a combination:
    every part (or ``new`` itself) keeps its parameters where ``old`` was or held the same kind,
    the others start from their defaults."""
    held = {type(p): p for p in (old.parts if isinstance(old, CombinedParams) else (old,))}
    if is_combination(new):
        return new.params_class(parts=tuple(held.get(c.params_class) or c.params_class()
                                            for c in new.parts))
    return held.get(new.params_class) or new.params_class()


# ---------------------------------------------------------------------------------------------
# the combination's component and its generated kernels
# ---------------------------------------------------------------------------------------------
#: the flavour of combination of each combinable kind
FLAVOURS: dict[str, type[Combined]] = {"disturbance": CombinedDisturbance,
                                        "sensor": CombinedSensor}


def combine(parts: tuple[type[Component], ...]) -> type[Combined]:
    """The combined component of ``parts``, made once per process.

    Parameters
    ----------
    parts : tuple of Component subclasses
        Two or more different components of one combinable kind (:data:`FLAVOURS`), in the
        order of the combination.

    Returns
    -------
    type
        A subclass of the kind's flavour (:class:`CombinedDisturbance`,
        :class:`CombinedSensor`) with its own ``CombinedParams`` subclass and its generated
        kernels.
    """
    parts = tuple(parts)
    kinds = {getattr(c, "kind", None) for c in parts}
    if (len(parts) < 2 or len(set(parts)) != len(parts) or len(kinds) != 1
            or next(iter(kinds)) not in FLAVOURS):
        raise ValueError("a combination needs two or more different components of one kind "
                         f"of {', '.join(FLAVOURS)}: {parts}")
    comp = _combinations.get(parts)
    if comp is None:
        comp = _combinations[parts] = _make(parts)
    return comp


def _make(parts: tuple[type[Component], ...]) -> type[Combined]:
    kind = parts[0].kind
    flavour = FLAVOURS[kind]
    names = tuple(REGISTRIES[kind].name_of(c) for c in parts)
    flavour.refuse(parts, names)
    declared = flavour.declared(parts, names)
    mod = _module(kind, parts, _SOURCES[kind](parts))
    label = "+".join(names)
    params_class = type("CombinedParams", (CombinedParams,),
                        {"__module__": __name__, "__qualname__": f"CombinedParams[{label}]",
                         "section": kind})
    comp = type(flavour.__name__, (flavour,), {
        "__module__": __name__, "__qualname__": f"{flavour.__name__}[{label}]",
        "name": label, "parts": parts, "part_names": names,
        "source": "; ".join(dict.fromkeys(c.source for c in parts)),
        "params_class": params_class, **declared,
        "kernels": {role: getattr(mod, role) for role in flavour.roles}})
    params_class.component = comp
    comp.check()
    return comp


def _currents(parts) -> list[int]:
    """Indices of the parts that have a current."""
    return [i for i, c in enumerate(parts) if c.signal_names == FORCES_AND_CURRENT]


def _own_signals(c: type[Component]) -> tuple[str, ...]:
    """A sensor's signals beyond the measured state it records first (if it does)."""
    n = len(MEASURED)
    return c.signal_names[n:] if c.signal_names[:n] == MEASURED else c.signal_names


def _prefixed(parts, names, per_part: list[tuple[str, ...]], taken: tuple[str, ...],
              what: str) -> tuple[str, ...]:
    """The parts' names ``per_part``, concatenated, prefixed by the part only where two would
    collide or one is in ``taken``."""
    flat = [s for group in per_part for s in group]
    clash = {s for s in flat if flat.count(s) > 1 or s in taken}
    out = tuple(f"{_ident(n)}_{s}" if s in clash else s
                for n, group in zip(names, per_part, strict=True) for s in group)
    if len(set(out) | set(taken)) != len(out) + len(taken):
        raise ConfigError(f"{parts[0].kind}.kind", list(names), f"cannot be combined: their "
                          f"{what} names collide even when prefixed ({', '.join(out)})")
    return out


def _ident(name: str) -> str:
    """A part's name as a prefix of column names (``gauss-markov`` -> ``gauss_markov``)."""
    return re.sub(r"\W+", "_", name)


def _tuple(items: list[str]) -> str:
    """Python text of the tuple of ``items``."""
    if not items:
        return "()"
    return f"({items[0]},)" if len(items) == 1 else f"({', '.join(items)})"


def _slices(parts) -> list[str]:
    """The expression of each part's slice of the combined state."""
    out, o = [], 0
    for c in parts:
        n = len(c.state_names)
        out.append(_tuple([f"state[{o + j}]" for j in range(n)]))
        o += n
    return out


def _flat(parts, var: str) -> str:
    """The flat tuple of the parts' states ``{var}0``, ``{var}1`` …"""
    return _tuple([f"{var}{i}[{j}]" for i, c in enumerate(parts)
                   for j in range(len(c.state_names))])


def _imports(parts, roles) -> list[str]:
    """The generated module's head: the parts' kernels bound to ``<role>_<i>``."""
    lines = ["# generated by usvtrack.models.combined: do not edit",
             "from usvtrack.core.jit import kernel"]
    for i, c in enumerate(parts):
        for role in roles:
            fn = c.kernels[role].py_func
            lines.append(f"from {fn.__module__} import {fn.__qualname__} as {role}_{i}")
    return lines


def _disturbance_source(parts) -> str:
    """The text of a sum of disturbances' kernel module."""
    n = len(parts)
    lines = _imports(parts, Disturbance.roles)
    sl = _slices(parts)
    cur = _currents(parts)
    add = [" + ".join(f"w{i}[{j}]" for i in range(n)) for j in range(3)]
    if cur:
        add += [" + ".join(f"w{i}[{j}]" for i in cur) for j in (3, 4)]
    lines += ["", "", "@kernel", "def init(p):"]
    lines += [f"    s{i} = init_{i}(p[{i}])" for i in range(n)]
    lines += [f"    return {_flat(parts, 's')}", "", "", "@kernel",
              "def update(t, Ts, state, p):"]
    lines += [f"    s{i} = update_{i}(t, Ts, {sl[i]}, p[{i}])" for i in range(n)]
    lines += [f"    return {_flat(parts, 's')}", "", "", "@kernel",
              f"def _add({', '.join(f'w{i}' for i in range(n))}):",
              f"    return {_tuple(add)}", "", "", "@kernel",
              "def stages(t, h, state, p):"]
    lines += [f"    a{i}, m{i}, e{i} = stages_{i}(t, h, {sl[i]}, p[{i}])" for i in range(n)]
    lines.append("    return " + _tuple([f"_add({', '.join(f'{x}{i}' for i in range(n))})"
                                           for x in "ame"]))
    return "\n".join(lines) + "\n"


def _sensor_source(parts) -> str:
    """The text of a chain of sensors' kernel module: part ``i`` measures part ``i − 1``'s
    ``eta_m``; the signals are the last ``eta_m`` and each part's own beyond it."""
    n, m = len(parts), len(MEASURED)
    lines = _imports(parts, Sensor.roles)
    lines += ["", "", "@kernel", "def init(p):",
              "    return " + _tuple([f"init_{i}(p[{i}])" for i in range(n)]), "", "",
              "@kernel", "def step(k, eta_nu, state, p):"]
    for i in range(n):
        lines.append(f"    e{i}, g{i}, s{i} = step_{i}(k, {'eta_nu' if i == 0 else f'e{i - 1}'}"
                     f", state[{i}], p[{i}])")
    first = [m if parts[i].signal_names[:m] == MEASURED else 0 for i in range(n)]
    signals = [f"e{n - 1}[{j}]" for j in range(m)] + [
        f"g{i}[{j}]" for i in range(n) for j in range(first[i], len(parts[i].signal_names))]
    lines.append(f"    return e{n - 1}, {_tuple(signals)}, "
                 f"{_tuple([f's{i}' for i in range(n)])}")
    return "\n".join(lines) + "\n"


#: the generator of each flavour's kernel module
_SOURCES = {"disturbance": _disturbance_source, "sensor": _sensor_source}


def _module(kind: str, parts, text: str) -> ModuleType:
    """The combination's kernel module, written once into the cache and imported by name
    (:func:`usvtrack.core.jit.generated_module`)."""
    return generated_module(f"{kind}s", "combined", text,
                            (c.kernels[r].py_func.__module__ for c in parts
                             for r in FLAVOURS[kind].roles))
