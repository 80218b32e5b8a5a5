"""Shared fixtures: paper runs are computed once per test session (compiled code is cached on
disk, so only the first session on a machine pays for compilation)."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

import usvtrack


@functools.cache
def _paper_run(which: str, quantizer: str = "hlq"):
    return usvtrack.simulate(usvtrack.paper_scenario(which, quantizer=quantizer))


@pytest.fixture(scope="session")
def paper_run():
    """``paper_run("I")`` → the Result of the paper preset (cached for the session)."""
    return _paper_run


def _numpy_draws(study, k: int) -> list:
    """Case ``k``'s values as numpy's ``Generator.uniform``/``normal`` give them, entry after
    entry from the case's own seed, and its grid position (grid points in row-major order,
    replicates fastest): the reference of a study's draws."""
    rng = np.random.default_rng(np.random.SeedSequence(study.seed, spawn_key=(k,)))
    pos = dict(zip((v.index for v in study.grid_axes),
                   np.unravel_index(k // study.replicates, study.grid_shape), strict=True))
    out = []
    for v in study.vary:
        a = v.arg
        if v.is_grid:
            out.append(v.grid()[int(pos[v.index])])
        elif v.kind == "uniform":
            out.append(float(rng.uniform(a[0], a[1])))
        elif v.kind == "normal":
            out.append(float(rng.normal(a[0], a[1])))
        elif v.kind == "loguniform":
            out.append(math.exp(rng.uniform(math.log(a[0]), math.log(a[1]))))
        else:  # polar
            lo, hi = a["distance"]
            d = math.sqrt(rng.uniform(lo * lo, hi * hi)) if a["area"] else rng.uniform(lo, hi)
            out.append((float(d), float(rng.uniform(*a["bearing"])),
                        float(rng.uniform(*a["heading"]))))
    return out


@pytest.fixture(scope="session")
def numpy_draws():
    """``numpy_draws(study, k)`` → case ``k``'s values drawn with numpy entry by entry."""
    return _numpy_draws
