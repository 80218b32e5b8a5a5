"""Benchmarks: every controller of a suite on every scenario of it, through the study store.

A suite is a TOML file (the built-in ones are in ``usvtrack/studies/suites/``)::

    [suite]
    name = "quick"
    description = "…"
    horizon = 60.0                  # optional: simulation.T of every scenario

    [controllers.paper]             # label -> dotted-path changes (the law and its gains)
    "controller.name" = "paper"
    [controllers.pid-los]
    gains = "tuned/pid-los.toml"    # optional: a TOML fragment [controller] (usvtrack tune)
    "controller.name" = "pid-los"
    [controllers.smc.gains]         # or one fragment per vessel model (usvtrack tune --vessel)
    default = "tuned/paper/smc.toml"          # optional: every other vessel
    cybership2 = "tuned/cybership2/smc.toml"
    otter = "tuned/otter/smc.toml"

    [quantizers.hlq]                # label -> changes applied to every scenario ({}: its own)
    [quantizers.none]
    "quantizer.u.kind" = "none"
    "quantizer.r.kind" = "none"

    [[scenarios]]
    name = "paper-I"
    base = "paper-I"                # a preset, or a scenario file relative to the suite
    role = "test"                   # "test" (benchmarked), "train" (for tuning) or "both"
    set = { "disturbance.k_d" = 0.02 }
    sensor = "rtk"                  # optional: a navigation grade (usvtrack.models.grades),
    estimator = "kalman"            #   in the units of the scenario's vessel; and the filter

Each test scenario is one study (``DIR/studies/<scenario>/``: resumable, ``--dask``) whose cases
are the controllers × quantizers (``options`` entries), each controller with the gains of the
scenario's vessel model (its own fragment, else ``default``, else the component's defaults);
the leaderboard is read back from the stores and names the gain set of every run (``gains``).
A controller's metrics are those of ``docs/metrics.md``, computed over every sample.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..config import PRESETS, _fmt, load_config, preset
from ..core.component import SLOTS
from ..core.files import atomic_dir, atomic_file, check_out
from ..core.params import ConfigError
from ..models.grades import GRADES, grade_settings, kalman_settings
from .study import loads_study
from .sweep import open_store, run_study

__all__ = ["Suite", "load_suite", "base_ref", "suite_names", "run_benchmark", "leaderboard_rows",
           "LEADERBOARD_COLUMNS", "RANKED", "SUITES_DIR"]

SUITES_DIR = Path(__file__).with_name("suites")
ROLES = ("test", "train", "both")
#: the leaderboard's columns, in order
LEADERBOARD_COLUMNS = ("controller", "scenario", "status", "max_R_n", "iae", "itae",
                       "rms_steady", "settling_time", "effort", "total_variation",
                       "transmissions_per_s", "wall_s", "verdict", "gains")
#: the oracle's verdicts of a benchmark's scenarios (``--feasibility``), in its directory
VERDICTS = "feasibility.json"
#: metrics ranked in leaderboard.md (all: smaller is better), with their units
RANKED = {"iae": "m s", "itae": "m s²", "rms_steady": "m", "settling_time": "s",
          "max_R_n": "-", "effort": "(force)² s", "total_variation": "force",
          "transmissions_per_s": "1/s"}
_MANIFEST = "benchmark.toml"


@dataclass(frozen=True)
class SuiteScenario:
    """One scenario of a suite: a base and the changes to it."""

    name: str
    base: str
    role: str
    changes: tuple[tuple[str, Any], ...]


@dataclass(frozen=True)
class Suite:
    """A parsed suite (see the module docstring)."""

    name: str
    description: str
    text: str
    root: Path
    #: label -> the changes of the law (without its gains)
    controllers: dict[str, tuple[tuple[str, Any], ...]]
    #: label -> vessel model (or ``"default"``) -> the gains fragment's path, as written
    gains: dict[str, dict[str, str]]
    quantizers: dict[str, tuple[tuple[str, Any], ...]]
    scenarios: tuple[SuiteScenario, ...]
    horizon: float | None
    #: label -> vessel model (or ``"default"``) -> the fragment's changes
    gain_changes: dict[str, dict[str, tuple[tuple[str, Any], ...]]]

    def of_role(self, role: str) -> tuple[SuiteScenario, ...]:
        """The scenarios benchmarked (``"test"``) or tuned on (``"train"``)."""
        return tuple(s for s in self.scenarios if s.role in (role, "both"))

    def base_of(self, sc: SuiteScenario):
        """The scenario's base as a Scenario (a preset, or a file relative to the suite)."""
        return _base_scenario(sc.base, self.root)

    def scenario_of(self, sc: SuiteScenario):
        """The scenario as its study runs it, before the controller and the quantizers: its
        base, its changes, then the suite's horizon (:func:`study_text`)."""
        s = self.base_of(sc).set_all(list(sc.changes))
        return s.set("simulation.T", self.horizon) if self.horizon else s

    def vessel_of(self, sc: SuiteScenario) -> str:
        """The vessel model of a scenario (its base with its changes)."""
        return self.scenario_of(sc).component_name("vessel")

    def gain_set(self, label: str, vessel: str) -> str | None:
        """The fragment a controller runs with on vessel model ``vessel``: its own, else the
        ``default`` one, else None (the component's defaults)."""
        by = self.gains.get(label, {})
        return by.get(vessel, by.get("default"))

    def controllers_for(self, sc: SuiteScenario) -> dict[str, tuple[tuple[str, Any], ...]]:
        """Every controller's changes on scenario ``sc``: the law, then the gains tuned for
        the scenario's vessel (:meth:`gain_set`)."""
        vessel = self.vessel_of(sc)
        out = {}
        for label, ch in self.controllers.items():
            by = self.gain_changes.get(label, {})
            out[label] = ch + by.get(vessel, by.get("default", ()))
        return out


def _base_scenario(base: str, root: Path):
    """A suite scenario's ``base``: a preset, or a scenario file relative to the suite."""
    return preset(base) if base in PRESETS else load_config(str(root / base))


def suite_names() -> tuple[str, ...]:
    """The built-in suites."""
    return tuple(sorted(p.stem for p in SUITES_DIR.glob("*.toml")))


def _changes(where: str, table: Any) -> tuple[tuple[str, Any], ...]:
    if not isinstance(table, dict):
        raise ConfigError(where, table, "must be a table of dotted-path changes")
    return tuple((str(k), v) for k, v in table.items())


def _gains(where: str, path: Path) -> tuple[tuple[str, Any], ...]:
    """The ``[controller]`` table of a gains fragment as changes."""
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(where, str(path), "not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(where, str(path), f"is not valid TOML: {exc}") from None
    table = data.get("controller")
    if not isinstance(table, dict) or "name" not in table:
        raise ConfigError(where, str(path), "must hold a [controller] table with its name")
    return (("controller.name", table["name"]),) + tuple(
        (f"controller.{k}", v) for k, v in table.items() if k != "name")


def load_suite(name: str | Path) -> Suite:
    """A built-in suite by name, or a suite file."""
    path = Path(name)
    if not path.suffix and (SUITES_DIR / f"{name}.toml").exists():
        path = SUITES_DIR / f"{name}.toml"
    if not path.is_file():
        raise ConfigError("SUITE", str(name), "must be a suite file or one of "
                          + ", ".join(suite_names()))
    text = path.read_text(encoding="utf-8")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(str(path), "(file)", f"is not valid TOML: {exc}") from None
    return _parse(data, text, path.resolve().parent)


def _parse(data: dict[str, Any], text: str, root: Path) -> Suite:
    for key in data:
        if key not in ("suite", "controllers", "quantizers", "scenarios"):
            raise ConfigError(key, data[key], "unknown section; allowed: suite, controllers, "
                              "quantizers, scenarios")
    meta = data.get("suite", {})
    horizon = meta.get("horizon")
    if horizon is not None and not (isinstance(horizon, (int, float)) and horizon > 0):
        raise ConfigError("suite.horizon", horizon, "must be a number > 0 (seconds)")
    ctrls, gains, gain_changes = {}, {}, {}
    for label, table in data.get("controllers", {}).items():
        table = dict(table) if isinstance(table, dict) else table
        g = table.pop("gains", None) if isinstance(table, dict) else None
        ctrls[label] = _changes(f"controllers.{label}", table)
        if g is not None:
            gains[label], gain_changes[label] = _gain_sets(f"controllers.{label}.gains", g,
                                                           root)
    if not ctrls:
        raise ConfigError("controllers", None, "a suite needs at least one controller")
    quants = {label: _changes(f"quantizers.{label}", t)
              for label, t in data.get("quantizers", {"own": {}}).items()}
    scens = []
    for i, sc in enumerate(data.get("scenarios", [])):
        where = f"scenarios[{i}]"
        if not isinstance(sc, dict) or not isinstance(sc.get("name"), str) \
                or not isinstance(sc.get("base"), str):
            raise ConfigError(where, sc, "must be a table with a name and a base")
        role = sc.get("role", "test")
        if role not in ROLES:
            raise ConfigError(f"{where}.role", role, "must be one of " + ", ".join(ROLES))
        for key in sc:
            if key not in ("name", "base", "role", "set", "sensor", "estimator"):
                raise ConfigError(f"{where}.{key}", sc[key], "unknown key; allowed: name, base, "
                                  "role, set, sensor, estimator")
        changes = _changes(f"{where}.set", sc.get("set", {}))
        changes += _navigation(where, sc, root, changes)
        scens.append(SuiteScenario(sc["name"], sc["base"], role, changes))
    if not scens:
        raise ConfigError("scenarios", None, "a suite needs at least one scenario")
    names = [s.name for s in scens]
    if len(set(names)) != len(names):
        raise ConfigError("scenarios", names, "names must be distinct")
    return Suite(str(meta.get("name", "suite")), str(meta.get("description", "")), text, root,
                 ctrls, gains, quants, tuple(scens), float(horizon) if horizon else None,
                 gain_changes)


def _gain_sets(where: str, g: Any, root: Path) -> tuple[dict[str, str], dict[str, tuple]]:
    """A controller's ``gains``: one fragment (for every vessel) or a table vessel model →
    fragment; every fragment must name the same law."""
    from ..models import VESSELS

    table = {"default": g} if isinstance(g, str) else g
    if not isinstance(table, dict) or not table:
        raise ConfigError(where, g, "must be a fragment's path or a table of vessel = path")
    allowed = ("default", *VESSELS)
    paths, changes = {}, {}
    for vessel, path in table.items():
        if vessel not in allowed:
            raise ConfigError(f"{where}.{vessel}", path, "the key must be a vessel model or "
                              f"default: one of {', '.join(allowed)}")
        if not isinstance(path, str):
            raise ConfigError(f"{where}.{vessel}", path, "must be a fragment's path (a string)")
        paths[vessel] = path
        changes[vessel] = _gains(f"{where}.{vessel}", root / path)
    laws = {ch[0][1] for ch in changes.values()}
    if len(laws) > 1:
        raise ConfigError(where, sorted(laws), "every fragment of one controller must name "
                          "the same law")
    return paths, changes


def _navigation(where: str, sc: dict[str, Any], root: Path,
                changes: tuple[tuple[str, Any], ...]) -> tuple[tuple[str, Any], ...]:
    """The changes of a scenario's ``sensor`` grade and ``estimator`` (``none`` or ``kalman``,
    told the grade), in the units of the scenario's vessel
    (:func:`usvtrack.models.grades.grade_settings`)."""
    grade, est = sc.get("sensor"), sc.get("estimator", "none")
    if grade is None:
        if "estimator" in sc:
            raise ConfigError(f"{where}.estimator", est, "needs a sensor grade")
        return ()
    if grade not in GRADES:
        raise ConfigError(f"{where}.sensor", grade, f"must be one of {', '.join(GRADES)}")
    if est not in ("none", "kalman"):
        raise ConfigError(f"{where}.estimator", est, "must be one of none, kalman")
    base = _base_scenario(sc["base"], root)
    vessel = base.set_all(list(changes)).component_name("vessel")
    out = grade_settings(grade, vessel, seed=1)
    return tuple(out + (kalman_settings(grade, vessel) if est == "kalman" else []))


def _table(header: str, changes: tuple[tuple[str, Any], ...]) -> list[str]:
    return [header] + [f"{_fmt(k)} = {_fmt(v)}" for k, v in changes]


def base_ref(suite: Suite, sc: SuiteScenario) -> str:
    """The study file's ``base`` of a suite scenario: a preset name or an absolute path."""
    return sc.base if sc.base in PRESETS else str((suite.root / sc.base).resolve())


def study_text(suite: Suite, sc: SuiteScenario, controllers: dict | None = None,
               extra: list[str] | None = None, log_every: int = 50) -> str:
    """The study of one scenario: its controllers × quantizers as ``options`` entries."""
    fixed = list(sc.changes) + ([("simulation.T", suite.horizon)] if suite.horizon else [])
    fixed.append(("simulation.log_every", log_every))
    lines = ["[study]", f"name = {_fmt(f'{suite.name}-{sc.name}')}",
             f"base = {_fmt(base_ref(suite, sc))}",
             "", *_table("[set]", tuple(fixed)), "", "[[vary]]", 'field = "controller"']
    for label, ch in (controllers or suite.controllers_for(sc)).items():
        lines += _table(f"[vary.options.{_fmt(label)}]", ch)
    lines += ["", "[[vary]]", 'field = "quantizers"']
    for label, ch in suite.quantizers.items():
        lines += _table(f"[vary.options.{_fmt(label)}]", ch)
    return "\n".join(lines + (extra or [])) + "\n"


def _combinations(study):
    """The first case of each combination of components in ``study``."""
    seen = set()
    for k in range(study.n_cases):
        s, _, _ = study.case(k)
        key = tuple(s.component(slot.attr) for slot in SLOTS)
        if key not in seen:
            seen.add(key)
            yield s


def _warm_up(study) -> None:
    """Compile every combination of the study before it is timed (``wall_s`` then measures
    the runs, not the compiler)."""
    from ..sim.simulate import simulate

    for s in _combinations(study):
        simulate(s.replace(simulation=s.simulation.replace(T=s.simulation.Ts)))


def check_study_components(studies) -> None:
    """Every combination of components of every case checked before anything is made
    (:func:`usvtrack.sim.compose.check_components`: the contracts, and what a component needs
    to run — CasADi for ``mpc``): a ConfigError names the first that cannot run."""
    from ..sim.compose import check_components

    for _sc, study in studies:
        for s in _combinations(study):
            check_components(s)


def _check_manifest(out: Path, suite: Suite, overwrite: bool) -> None:
    """An existing DIR is resumed only if it holds the same suite."""
    man = out / _MANIFEST
    if out.is_dir() and any(out.iterdir()):
        if man.is_file() and man.read_text(encoding="utf-8") == suite.text:
            return
        if not overwrite:
            raise ConfigError("--out", str(out), "holds something else than this suite's "
                              "benchmark: choose another directory, or --overwrite")
        shutil.rmtree(out)
    check_out(out)


def run_benchmark(suite: Suite | str, out: str | Path, *, workers: int | None = None,
                  dask: str | None = None, dask_timeout: float = 10.0, figures: bool = True,
                  progress: bool = False, overwrite: bool = False,
                  feasibility: bool = False) -> list[dict[str, Any]]:
    """Run (or resume) a suite's benchmark into ``out``; writes the leaderboard and figures and
    returns its rows. ``feasibility``: decide each scenario (× quantizers) with the oracle
    (:func:`usvtrack.studies.feasibility.cached_verdict`, cached per scenario) and show the
    verdicts beside the leaderboard."""
    suite = suite if isinstance(suite, Suite) else load_suite(suite)
    out = Path(out)
    studies = [(sc, loads_study(study_text(suite, sc), suite.root))
               for sc in suite.of_role("test")]  # every case validated before anything is made
    check_study_components(studies)
    _check_manifest(out, suite, overwrite)
    out.mkdir(parents=True, exist_ok=True)
    (out / _MANIFEST).write_text(suite.text, encoding="utf-8")
    for i, (sc, study) in enumerate(studies):
        if progress:  # a line per scenario, its study's progress under it
            print(f"benchmark {suite.name}: scenario {i + 1}/{len(studies)} {sc.name}, "
                  f"{study.n_cases} runs", file=sys.stderr, flush=True)
        _warm_up(study)
        run_study(study, out / "studies" / sc.name, workers=workers, dask=dask,
                  dask_timeout=dask_timeout, progress=progress)
    if feasibility:
        _decide(suite, studies, out, progress)
    rows = leaderboard_rows(suite, out)
    _write_leaderboard(suite, rows, out)
    if figures:
        if progress:
            print(f"benchmark {suite.name}: the overlay figures", file=sys.stderr, flush=True)
        _write_figures(suite, studies, out, workers if dask is None else None)
    return rows


def _board_name(suite: Suite, scenario: str, quantizers: str) -> str:
    """A leaderboard's scenario column: the scenario, with its quantizers when a suite has
    several."""
    return f"{scenario}/{quantizers}" if len(suite.quantizers) > 1 else scenario


def _variants(suite: Suite, studies):
    """``(leaderboard name, scenario)`` of every benchmarked scenario × quantizers: the first
    case of each quantizer setting of its study (the controllers' cases differ in the law
    alone, which a verdict does not depend on)."""
    for sc, study in studies:
        seen = set()
        for k in range(study.n_cases):
            s, values, _ = study.case(k)
            if values["quantizers"] not in seen:
                seen.add(values["quantizers"])
                yield _board_name(suite, sc.name, values["quantizers"]), s


def _decide(suite: Suite, studies, out: Path, progress: bool) -> None:
    """The oracle's verdict of every scenario into ``out/feasibility.json``."""
    from .feasibility import cached_verdict

    verdicts = {}
    todo = list(_variants(suite, studies))
    for i, (name, s) in enumerate(todo):
        if progress:
            print(f"benchmark {suite.name}: feasibility {i + 1}/{len(todo)} {name}",
                  file=sys.stderr, flush=True)
        doc = cached_verdict(s)
        w = doc.get("witness") or {}
        cert = doc.get("certificate")
        verdicts[name] = {"verdict": doc["verdict"], "witness_max_R_n": w.get("max_R_n"),
                          "certificate": cert["statement"] if cert else None,
                          "horizon_s": doc["horizon_s"], "wall_s": doc["wall_s"]}
    with atomic_file(out / VERDICTS) as tmp:
        tmp.write_text(json.dumps(verdicts, indent=2) + "\n", encoding="utf-8")


def verdicts_of(out: str | Path) -> dict[str, dict[str, Any]]:
    """The verdicts a benchmark with ``feasibility`` wrote into ``out`` (empty without)."""
    path = Path(out) / VERDICTS
    return json.loads(path.read_text(encoding="utf-8")) if path.is_file() else {}


def _row(controller: str, scenario: str, r: dict[str, Any]) -> dict[str, Any]:
    def add(a: str, b: str) -> float | None:
        x, y = r.get(a), r.get(b)
        return None if x is None or y is None else float(x) + float(y)

    return {"controller": controller, "scenario": scenario, "status": r["status"],
            "max_R_n": r["max_R_n"], "iae": r["iae"], "itae": r["itae"],
            "rms_steady": r["rms_R_e_last_50s"], "settling_time": r["settling_time"],
            "effort": add("effort_u", "effort_r"),
            "total_variation": add("total_variation_u", "total_variation_r"),
            "transmissions_per_s": add("transmissions_per_s_u", "transmissions_per_s_r"),
            "wall_s": r["wall_s"], "verdict": None, "gains": None}


def leaderboard_rows(suite: Suite, out: str | Path) -> list[dict[str, Any]]:
    """One row per controller and scenario (scenario × quantizer when a suite has several),
    read from the stores."""
    rows = []
    for sc in suite.of_role("test"):
        with open_store(Path(out) / "studies" / sc.name) as store:
            frame = store.frame()
        vessel = suite.vessel_of(sc)
        for r in frame.to_dict("records"):
            name = _board_name(suite, sc.name, r["quantizers"])
            row = _row(r["controller"], name, {k: _none(v) for k, v in r.items()})
            row["gains"] = suite.gain_set(r["controller"], vessel) or "defaults"
            rows.append(row)
    verdicts = verdicts_of(out)
    for row in rows:
        row["verdict"] = verdicts.get(row["scenario"], {}).get("verdict")
    return rows


def lost_bound(r: dict[str, Any]) -> bool:
    """A leaderboard row's run did not keep the bound: it ended early, or went past it."""
    return r["status"] != "ok" or r["max_R_n"] is None or r["max_R_n"] >= 1.0


def _none(v: Any) -> Any:
    return None if isinstance(v, float) and math.isnan(v) else v


def _fmt_cell(v: Any) -> str:
    return "–" if v is None else (f"{v:.4g}" if isinstance(v, float) else str(v))


def _rank_key(r: dict[str, Any] | None, metric: str) -> tuple[int, float]:
    """Completed runs by their value, then completed runs without one (never settled), then
    runs that ended early (or are missing)."""
    if r is None or r["status"] != "ok":
        return (2, 0.0)
    return (1, 0.0) if r[metric] is None else (0, float(r[metric]))


def scenario_ranks(rows: list[dict[str, Any]], metric: str) -> dict[tuple[str, str], int]:
    """The rank of every controller on every scenario (1 = best; ties share a rank; a run
    that ended early ranks after every completed one)."""
    scen = list(dict.fromkeys(r["scenario"] for r in rows))
    ctrl = list(dict.fromkeys(r["controller"] for r in rows))
    cell = {(r["controller"], r["scenario"]): r for r in rows}
    ranks = {}
    for s in scen:
        keys = {c: _rank_key(cell.get((c, s)), metric) for c in ctrl}
        for c in ctrl:
            ranks[c, s] = 1 + sum(k < keys[c] for k in keys.values())
    return ranks


def _ranked_table(rows: list[dict[str, Any]], metric: str) -> list[str]:
    """Controllers (by mean rank over every scenario) × scenarios."""
    scen = list(dict.fromkeys(r["scenario"] for r in rows))
    ctrl = list(dict.fromkeys(r["controller"] for r in rows))
    cell = {(r["controller"], r["scenario"]): r for r in rows}
    ranks = scenario_ranks(rows, metric)
    mean = {c: sum(ranks[c, s] for s in scen) / len(scen) for c in ctrl}
    L = ["| controller | mean rank | " + " | ".join(scen) + " |",
         "|---|---|" + "---|" * len(scen)]
    for c in sorted(ctrl, key=lambda c: mean[c]):
        vals = []
        for s in scen:
            r = cell.get((c, s))
            vals.append("" if r is None else _failed(r) if r["status"] != "ok"
                        else _fmt_cell(r[metric]))
        L.append(f"| {c} | {mean[c]:.2f} | " + " | ".join(vals) + " |")
    return L


def _failed(r: dict[str, Any]) -> str:
    """A cell of a run that ended early; ``†`` when the oracle proved its scenario feasible
    (the loss is the law's)."""
    return f"✗ {r['status']}" + ("†" if r.get("verdict") == "feasible" else "")


def _success_table(rows: list[dict[str, Any]]) -> list[str]:
    decided = any(r.get("verdict") for r in rows)
    L = ["| controller | completed (ok) | ok and R_e < b1 throughout | cases |"
         + (" bound lost on a feasible scenario |" if decided else ""),
         "|---|---|---|---|" + ("---|" if decided else "")]
    for c in dict.fromkeys(r["controller"] for r in rows):
        mine = [r for r in rows if r["controller"] == c]
        ok = [r for r in mine if r["status"] == "ok"]
        held = [r for r in mine if not lost_bound(r)]
        lost = [r for r in mine if r.get("verdict") == "feasible" and lost_bound(r)]
        L.append(f"| {c} | {len(ok)} ({100 * len(ok) / len(mine):.0f} %) | {len(held)} "
                 f"({100 * len(held) / len(mine):.0f} %) | {len(mine)} |"
                 + (f" {len(lost)} |" if decided else ""))
    return L


def _feasibility_table(out: Path) -> list[str]:
    verdicts = verdicts_of(out)
    if not verdicts:
        return []
    L = ["", "## Feasibility", "",
         "The oracle's verdict on each scenario (`usvtrack feasibility`, docs/feasibility.md): "
         "`feasible` with the max R_n of a witness replayed through the simulator, "
         "`infeasible` with its proof, or `undecided`. `†` in the tables below marks a run "
         "that ended early on a feasible scenario: the law's failure, not the scenario's.", "",
         "| scenario | verdict | witness max R_n | proof | horizon [s] |", "|---|---|---|---|---|"]
    for name, v in verdicts.items():
        L.append(f"| {name} | {v['verdict']} | {_fmt_cell(v['witness_max_R_n'])} | "
                 f"{v['certificate'] or '–'} | {v['horizon_s']:g} |")
    return L


def _markdown(suite: Suite, rows: list[dict[str, Any]], out: Path | None = None) -> str:
    L = [f"# Benchmark: suite {suite.name}", "", suite.description, "",
         "Every metric over every control sample (`docs/metrics.md`); smaller is better. On "
         "each scenario the controllers are ranked by the metric among the runs that "
         "completed (`ok`); a completed run without a value (never settled) ranks after "
         "those, a run that ended early (`✗`, with its status) after every completed one; "
         "ties share a rank. The mean rank is over every scenario.", "",
         "## Gains", ""]
    for label, ch in suite.controllers.items():
        own = ("the component's defaults" + (" and the suite's settings" if len(ch) > 1
                                             else ""))
        by = suite.gains.get(label, {})
        sets = [f"`{p}`" + ("" if list(by) == ["default"] else f" ({v})")
                for v, p in by.items()]
        if by and "default" not in by:
            sets.append(f"{own} (every other vessel)")
        L.append(f"- `{label}`: " + (f"tuned: {', '.join(sets)}" if by else own))
    L += [*(_feasibility_table(out) if out is not None else []),
          "", "## Success", "", *_success_table(rows)]
    for metric, unit in RANKED.items():
        L += ["", f"## {metric} [{unit}]", "", *_ranked_table(rows, metric)]
    return "\n".join(L) + "\n"


def _write_leaderboard(suite: Suite, rows: list[dict[str, Any]], out: Path) -> None:
    import csv

    from ..outputs.tables import latex_table

    with atomic_file(out / "leaderboard.csv") as tmp:
        with open(tmp, "w", newline="", encoding="utf-8") as f:
            w = csv.DictWriter(f, fieldnames=list(LEADERBOARD_COLUMNS))
            w.writeheader()
            w.writerows(rows)
    with atomic_file(out / "leaderboard.tex") as tmp:
        tmp.write_text(latex_table(rows, LEADERBOARD_COLUMNS,
                                   caption=f"Benchmark, suite {suite.name}"), encoding="utf-8")
    with atomic_file(out / "leaderboard.md") as tmp:
        tmp.write_text(_markdown(suite, rows, out), encoding="utf-8")


#: the signals of the overlay figures of a benchmark (besides the trajectories)
_OVERLAYS = ("R_e", "Q_tau_u", "Q_tau_r")


def _write_figures(suite: Suite, studies, out: Path, workers: int | None = None) -> None:
    """Per scenario (and quantizer): the trajectories, R_e and the sent commands of every
    controller, overlaid. The runs are simulated again (the store keeps summaries only) and
    drawn on ``workers`` processes: each run returns the pixel-decimated view of its record
    (:func:`usvtrack.outputs.plots.view`), each group of views becomes its four figures."""
    jobs = []  # (scenario, quantizers label, scenario to run, rows of its overlay at most)
    for sc, study in studies:
        cases = [study.case(k) for k in range(study.n_cases)]
        per_group: dict[str, int] = {}
        for s, values, _ in cases:
            per_group[values["quantizers"]] = (per_group.get(values["quantizers"], 0)
                                               + s.simulation.n_steps + 1)
        jobs += [(sc.name, values["quantizers"], s.replace(name=values["controller"]),
                  per_group[values["quantizers"]]) for s, values, _ in cases]
    with atomic_dir(out / "figures", overwrite=True) as tmp, _pool(workers, len(jobs)) as run:
        views = run(_figure_view, [j[2] for j in jobs], [j[3] for j in jobs])
        groups: dict[tuple[str, str], list] = {}
        for (sc_name, q, _s, _rows), v in zip(jobs, views, strict=True):
            groups.setdefault((sc_name, q), []).append(v)
        stems = [f"{sc}-{q}" if sum(1 for key in groups if key[0] == sc) > 1 else sc
                 for sc, q in groups]
        run(_draw_group, list(groups.values()), stems, [tmp] * len(stems))


@contextlib.contextmanager
def _pool(workers: int | None, tasks: int):
    """``run(fn, *iterables)``: ``map`` over ``workers`` processes (in order), or in this
    process for one worker or one task."""
    workers = min(workers or os.cpu_count() or 1, max(tasks, 1))
    if workers == 1:
        yield lambda fn, *its: list(map(fn, *its))
        return
    from ..sim.batch import process_pool, stop_pool

    with process_pool(workers) as pool:
        try:
            yield lambda fn, *its: list(pool.map(fn, *its))
        except BaseException:  # Ctrl-C, an error: the queued figures are not drawn
            stop_pool(pool)
            raise


def _figure_view(s, overlay_rows: int):
    """In a worker: run ``s`` and keep what the benchmark's figures draw of it."""
    from ..outputs.plots import view
    from ..sim.simulate import simulate

    return view(simulate(s), ["fig2_trajectory"], overlay_rows=overlay_rows, signals=_OVERLAYS)


def _draw_group(views: list, stem: str, out: Path) -> None:
    """In a worker: the four figures of one scenario and quantizer, from its runs' views."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..outputs.plots import ext, plot_overlay, plot_trajectory

    for what, fig in (("trajectory", plot_trajectory(views)),
                      *((name, plot_overlay(views, name)) for name in _OVERLAYS)):
        fig.savefig(out / f"{stem}_{what}.{ext()}")
        plt.close(fig)
