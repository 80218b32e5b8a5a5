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
