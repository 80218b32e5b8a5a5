"""Cases as array rows: the compiled multi-case path of batches and studies gives the rows of the
per-case path, bit for bit, and refuses what it cannot serve."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import usvtrack
from usvtrack.config import PRESETS
from usvtrack.sim.batch import run_summaries, run_summary
from usvtrack.sim.flat import flatten, scenario_row
from usvtrack.sim.metrics import may_chatter
from usvtrack.studies.arrays import SPOT_EVERY, ArrayCases
from usvtrack.studies.study import loads_study
from usvtrack.studies.sweep import base_text, run_cases

PLUGINS = Path(__file__).with_name("plugins")


def _short(s, T=0.6):
    return s.replace(simulation=s.simulation.replace(T=T))


def _same(a, b) -> bool:
    return json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


def test_every_preset_in_one_compiled_call_equals_its_runs_alone():
    """Every preset (each combination of components the package ships), each twice with other
    initial states and in a mixed batch, gives the summaries of its runs alone."""
    cases = []
    for name in PRESETS:
        s = _short(usvtrack.load_config(name))
        cases += [s, s.set("initial.x", s.initial.x + 0.3).set("initial.r", 0.05)]
    batch = run_summaries(cases)
    alone = [run_summary(c) for c in cases]
    for c, a, b in zip(cases, alone, batch, strict=True):
        assert _same(a, b), c.name


def test_a_row_holds_every_number_and_rebuilds_the_arguments():
    """The flattened row lists the numbers depth first; integers and booleans survive as floats
    exactly; arrays are not in the row (the group shares them)."""
    s = usvtrack.load_config("otter-waypoints-gauss-markov")
    args, row = scenario_row(s)
    assert args[0] == tuple(row[:6])  # eta_nu0 first
    assert row[-1] == float(args[-1]) and row[-2] == args[-2]  # stop flag, bound
    assert len(row) == len(flatten(args)) and all(isinstance(x, float) for x in row)
    n_arrays = sum(isinstance(x, np.ndarray) for x in args.parts.reference)  # the waypoints
    assert n_arrays == 1


def _study(text: str, root=".", validate: bool = True):
    st = loads_study(text, root, validate=validate)
    return st, (st.text, st.root, base_text(st))


def _rows_equal(a, b):
    strip = [[{k: v for k, v in r.items() if k != "wall_s"} for r in rows] for rows in (a, b)]
    return _same(*strip)


MIXED = """
[study]
name = "mixed"
base = "paper-I"
seed = 7
replicates = 40
[set]
"simulation.T" = 0.8
"performance.b0" = 10.0
[[vary]]
polar = { distance = [0.5, 9.9], bearing = [-3.14, 3.14], heading = [-1.0, 1.0] }
[[vary]]
field = "initial.u"
normal = [0.0, 0.4]
[[vary]]
field = "disturbance.k_d"
values = [0.0, 0.03]
[[vary]]
field = "quantizer.u.delta"
loguniform = [0.005, 0.2]
[[vary]]
field = "controller.k2"
choice = [10.0, 20.0, 40.0]
"""


def test_study_rows_as_arrays_equal_the_rows_case_by_case():
    """A study mixing polar, normal, grid, log-uniform and choice entries, with cases that
    end early (the vessel starts up to 9.9 m away, b0 = 10 m), gives the very rows of the per-case
    path; the statuses are mixed, so both summary routes are exercised."""
    st, job = _study(MIXED)
    assert ArrayCases.of(st) is not None
    idx = list(range(st.n_cases))
    fast = run_cases(*job, True, idx)
    slow = run_cases(*job, False, idx)
    assert _rows_equal(fast, slow)
    statuses = {r["status"] for r in slow}
    assert "ok" in statuses and statuses - {"ok"}, statuses


def test_a_large_study_runs_through_the_block_with_the_same_rows(monkeypatch):
    """A study that holds BLOCK_MIN_SAMPLES samples in all takes the vectorised block for
    every chunk (here made large by lowering the threshold): the rows of the per-case path
    still, early ends and mixed statuses included."""
    import usvtrack.studies.arrays as arrays

    monkeypatch.setattr(arrays, "BLOCK_MIN_SAMPLES", 0)
    st, job = _study(MIXED.replace("seed = 7", "seed = 8"))  # not the cached study of above
    assert ArrayCases.of(st).block
    idx = list(range(st.n_cases))
    fast = run_cases(*job, True, idx)
    assert _rows_equal(fast, run_cases(*job, False, idx))
    assert len({r["status"] for r in fast}) >= 2


def test_a_drawn_value_out_of_range_is_recorded_as_the_per_case_path_records_it():
    """normal draws of disturbance.k_d (>= 0) fall below its range; those cases get the
    per-case row (status error, the field named), the others run as rows of the array. (A
    study file with such draws is refused when loaded; the workers load it unvalidated.)"""
    st, job = _study(MIXED.replace("values = [0.0, 0.03]", "normal = [0.0, 0.03]")
                     .replace("replicates = 40", "replicates = 12"), validate=False)
    idx = list(range(st.n_cases))
    fast = run_cases(*job, True, idx)
    assert _rows_equal(fast, run_cases(*job, False, idx))
    assert {r["status"] for r in fast} >= {"error"}
    assert {r["status"] for r in fast} - {"error"}
    assert all("disturbance.k_d" in r["message"] for r in fast if r["status"] == "error")


@pytest.mark.parametrize("entry", [
    '[[vary]]\nfield = "law"\n[vary.options.a]\n"controller.k1" = 0.01\n'
    '[vary.options.b]\n"controller.k1" = 0.02\n',
    '[[vary]]\nfield = "quantizer.u.kind"\nchoice = ["hlq", "none"]\n',
])
def test_studies_the_arrays_do_not_serve_go_case_by_case(entry):
    st, _ = _study('[study]\nbase = "paper-I"\nreplicates = 2\n[set]\n"simulation.T" = 0.2\n'
                   + entry)
    assert ArrayCases.of(st) is None


def test_a_derived_parameter_is_refused(monkeypatch):
    """The tide plug-in hands its kernel ``rate·Ts``, not ``rate``: a study of the rate is not
    a plain copy, so it runs case by case (and still gives its rows)."""
    monkeypatch.syspath_prepend(str(PLUGINS))
    text = ('[study]\nbase = "paper-I"\nreplicates = 3\n[set]\n"simulation.T" = 0.3\n'
            '"disturbance.kind" = "tide:Tide"\n[[vary]]\nfield = "disturbance.rate"\n'
            'uniform = [0.001, 0.01]\n')
    st, job = _study(text)
    assert ArrayCases.of(st) is None
    assert len(run_cases(*job, True, [0, 1, 2])) == 3


def test_a_failed_spot_check_sends_the_chunk_case_by_case():
    """Positions corrupted on purpose: the full build of case 0 (one in SPOT_EVERY) disagrees
    with its row, the array path gives up, the per-case path gives the rows."""
    st, _job = _study(MIXED)
    fast = ArrayCases.of(st)
    path = "disturbance.k_d"
    fast.positions[path] = [fast.positions[path][0] + 1]
    assert fast.rows(list(range(min(SPOT_EVERY, st.n_cases))), lambda k: None) is None
    assert fast.disabled and fast.rows([1, 2], lambda k: None) is None  # and stays off


def test_may_chatter_is_the_first_condition_of_the_warning(monkeypatch):
    """A case flagged False cannot carry a chattering warning: checked on the constructed
    laws of tests/test_statuses.py (growing sample-rate switching warns; steady switching does
    not but is flagged, conservatively) and on the paper's own run (neither)."""
    monkeypatch.syspath_prepend(str(PLUGINS))
    from usvtrack.sim.simulate import run_kernel

    base = usvtrack.paper_scenario("I").set("controller.name", "constructed:Chatter")
    base = base.replace(simulation=base.simulation.replace(T=10.0))
    base = base.set("quantizer.u.kind", "none").set("quantizer.r.kind", "none")
    cases = [base.replace(controller=base.controller.replace(a0=0.01, rate=r)) for r in (0.5, 0.0)]
    cases.append(_short(usvtrack.paper_scenario("I"), 10.0))
    chats = np.array([run_kernel(c)[4] for c in cases])
    warned = [bool(usvtrack.simulate(c, log_every=100).summary["warnings"]) for c in cases]
    assert warned == [True, False, False]
    assert may_chatter(chats).tolist() == [True, True, False]


def test_a_study_store_is_the_same_through_the_arrays(tmp_path):
    """run_study over a pool of two workers with the arrays and on one worker case by case:
    the same rows in the store (wall times aside)."""
    from usvtrack.studies.sweep import open_store, run_study

    p = tmp_path / "s.toml"
    p.write_text(MIXED.replace("replicates = 40", "replicates = 10"))
    run_study(p, tmp_path / "a", workers=2, chunk_size=7, progress=False)
    run_study(p, tmp_path / "b", workers=1, progress=False, arrays=False)
    frames = []
    for d in ("a", "b"):
        with open_store(tmp_path / d) as store:
            frames.append(store.frame().drop(columns="wall_s").sort_values("idx")
                          .reset_index(drop=True))
    assert len(frames[0]) == 20
    assert frames[0].equals(frames[1])


def test_a_chunk_split_into_several_calls_gives_the_same_summaries(monkeypatch):
    """Long chunks run in calls of at most MAX_CALL_SAMPLES samples (so that Ctrl-C is taken
    between them): one case per call gives the summaries of one call for all."""
    import usvtrack.sim.batch as batch

    s = _short(usvtrack.paper_scenario("III"), 0.4)
    cases = [s.set("initial.y", s.initial.y + 0.1 * i) for i in range(5)]
    whole = run_summaries(cases)
    monkeypatch.setattr(batch, "MAX_CALL_SAMPLES", 1)
    assert _same(run_summaries(cases), whole)
