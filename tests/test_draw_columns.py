"""A study's cases drawn as columns: numpy's own numbers for every case's seed, bit for bit,
computed for many cases at once; the range rule of a whole column is the rule of one value."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usvtrack import ConfigError
from usvtrack.core.params import check_number, in_range
from usvtrack.core.seeds import entropy_words, uniforms
from usvtrack.studies.study import loads_study

SEEDS = [0, 1, 7, 20261213, 2**32 - 1, 2**32 + 5, 2**70 + 12345, 2**127 + 3]
KEYS = [0, 1, 2, 63, 2**31, 2**32 - 1, 2**32, 2**32 + 3, 2**40 + 9]


@pytest.mark.parametrize("seed", SEEDS)
def test_the_numbers_of_every_key_are_numpys(seed):
    """``uniforms`` gives what numpy's ``Generator(PCG64(SeedSequence(seed, spawn_key=(k,))))``
    gives, for seeds of one to four 32-bit words and keys of one and two words."""
    U = uniforms(entropy_words(seed), np.array(KEYS, dtype=np.uint64), 13)
    for row, k in zip(U, KEYS, strict=True):
        rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(k,))))
        assert np.array_equal(row, rng.random(13)), k


def test_no_numbers_and_no_keys():
    assert uniforms(entropy_words(3), np.array([5], dtype=np.uint64), 0).shape == (1, 0)
    assert uniforms(entropy_words(3), np.zeros(0, dtype=np.uint64), 4).shape == (0, 4)
    with pytest.raises(ValueError):
        entropy_words(-1)


STUDY = """
[study]
name = "columns"
base = "paper-I"
seed = {seed}
replicates = 5
[[vary]]
polar = {{ distance = [1, 9], bearing = [-3.14159, 3.14159], heading = [-0.6, 0.6], area = {area} }}
[[vary]]
field = "disturbance.k_d"
values = [0, 0.02]
[[vary]]
field = "initial.u"
uniform = [-1, 2]
[[vary]]
field = "quantizer.u.delta"
loguniform = [0.005, 0.3]
[[vary]]
field = "controller.k1"
linspace = [1.0, 2.0, 3]
"""


@pytest.mark.parametrize(("seed", "area"), [(11, "false"), (2**40 + 1, "true")])
def test_columns_of_cases_in_any_order_are_the_draws_of_each_case(seed, area, numpy_draws):
    """Cases taken out of order and with gaps, as a resumed study takes them: each column holds
    each case's own value (grid values keep their type: ``0`` stays an int)."""
    study = loads_study(STUDY.format(seed=seed, area=area))
    ks = np.array([29, 0, 3, 17, 4, 22, 5, 12], dtype=np.int64)
    cols = study.draw_columns(ks)
    for i, k in enumerate(ks.tolist()):
        ref = numpy_draws(study, k)
        assert study.draws(k) == ref, k
        for v, col, want in zip(study.vary, cols, ref, strict=True):
            got = col[i] if v.is_grid else (tuple(float(c[i]) for c in col)
                                             if v.kind == "polar" else float(col[i]))
            assert got == want and type(got) is type(want), (k, v.field)


def test_changes_by_column_are_the_changes_of_each_case():
    """The stored values and dotted-path changes of a chunk equal those each case's scenario is
    built from (:meth:`Study.case`): the pose of a polar draw included."""
    study = loads_study(STUDY.format(seed=3, area="false"))
    ks = np.arange(0, study.n_cases, 4, dtype=np.int64)
    values, changes = study.change_columns(ks)
    for i, k in enumerate(ks.tolist()):
        s, vals, _ = study.case(k)
        assert {c: col[i] for c, col in values.items()} == vals
        assert s.initial.x == changes["initial.x"][i] and s.initial.psi == changes["initial.psi"][i]
        assert s.disturbance.k_d == changes["disturbance.k_d"][i]


METAS = [dict(lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open, kind=float, allow_inf=inf)
         for lo, hi in ((None, None), (0.0, None), (None, 2.0), (0.0, 2.0))
         for lo_open in (False, True) for hi_open in (False, True) for inf in (False, True)]


@pytest.mark.parametrize("m", METAS)
def test_the_range_of_a_column_is_the_range_of_each_value(m):
    """``in_range`` accepts a value exactly when ``check_number`` does: at and beside each
    bound, inside, outside, infinite and not a number."""
    x = np.array([-1.0, -5e-324, 0.0, 5e-324, 1.0, np.nextafter(2.0, 0.0), 2.0,
                  np.nextafter(2.0, 3.0), 3.0, math.inf, -math.inf, math.nan])
    want = []
    for v in x.tolist():
        try:
            check_number("f", v, m)
            want.append(True)
        except ConfigError:
            want.append(False)
    assert in_range(x, m).tolist() == want


def test_the_numbers_of_many_runs_at_once_are_those_of_each_run_alone():
    """``kernel_numbers`` on a 2-D array (numpy, column by column) and on one run's vector
    (Python numbers) give the same numbers, to the bit, also at the edges: no sample, no sample
    in the last-50-s window, a non-finite final error, a run that never left b_inf (last_out
    < 0), one outside it at its end, one that did not complete."""
    import usvtrack
    from usvtrack.core.status import DIVERGED, OK
    from usvtrack.sim.layout import (
        I_FINAL_RE,
        I_LAST_OUT,
        I_NWIN,
        I_SAMPLES,
        I_STATUS,
        I_T_END,
        N_INFO,
    )
    from usvtrack.sim.result import kernel_numbers, numbers_of

    cfg = usvtrack.paper_scenario("I")
    rng = np.random.default_rng(5)
    info = rng.uniform(0.0, 50.0, size=(9, N_INFO))
    info[:, I_SAMPLES] = np.floor(info[:, I_SAMPLES] * 1000)
    info[:, I_STATUS] = OK
    info[0, I_SAMPLES] = 0
    info[1, I_NWIN] = 0
    info[2, I_FINAL_RE] = np.inf
    info[3, I_FINAL_RE] = np.nan
    info[4, I_LAST_OUT] = -1.0
    info[5, I_LAST_OUT] = info[5, I_T_END] + 1.0
    info[6, I_STATUS] = DIVERGED
    many = kernel_numbers(cfg, info)
    for i in range(len(info)):
        alone = numbers_of(kernel_numbers(cfg, info[i]))
        assert alone == numbers_of(many, i), i
        assert {type(v) for v in alone.values()} <= {int, float, type(None)}
    assert numbers_of(many, 0)["transmissions_per_s_u"] is None
    assert numbers_of(many, 1)["rms_R_e_last_50s"] is None
    assert numbers_of(many, 2)["final_R_e"] is None and numbers_of(many, 3)["final_R_e"] is None
    assert numbers_of(many, 4)["settling_time"] == 0.0
    assert numbers_of(many, 5)["settling_time"] is None
    assert numbers_of(many, 6)["settling_time"] is None
