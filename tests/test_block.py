"""The vectorised batch path (:func:`usvtrack.sim.loop.run_block`): the same bits as the scalar
reference (:func:`~usvtrack.sim.loop.run_many`, case after case) and as single runs, for every
kind of ending, with slots refilled and closed up; and the loops it vectorises really are."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

import usvtrack
from usvtrack.config import preset
from usvtrack.core.status import OK
from usvtrack.sim import batch
from usvtrack.sim.batch import run_rows
from usvtrack.sim.compose import loop_module
from usvtrack.sim.flat import scenario_group
from usvtrack.sim.layout import I_SAMPLES, I_STATUS


def _cases(name: str, n: int, T: float, seed: int = 3) -> list:
    """``n`` cases around a preset: start positions moved, and (where the preset has the
    paper's disturbance) amplitudes from harmless to overwhelming, so that runs end at many
    different samples and with different statuses."""
    rng = np.random.default_rng(seed)
    base = preset(name)
    base = base.replace(simulation=base.simulation.replace(T=T))
    out = []
    for _ in range(n):
        c = base.set("initial.x", base.initial.x + float(rng.uniform(-1.0, 1.0)))
        if hasattr(base.disturbance, "k_d"):
            c = c.set("disturbance.k_d", float(rng.choice([0.01, 0.05, 30.0, 1e3, 1e5])))
        out.append(c)
    return out


def _both(cases: list) -> tuple:
    args, _key, _row = scenario_group(cases[0])
    P = np.array([scenario_group(c)[2] for c in cases])
    mod = loop_module(cases[0])
    return (run_rows(mod, args, P, cases[0], block=False),
            run_rows(mod, args, P, cases[0], block=True), mod)


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.array_equal(a, b, equal_nan=True))


@pytest.mark.parametrize("name", [
    "paper-I", "otter-waypoints-gauss-markov",  # arrays in the parameters, a stateful disturbance
    pytest.param("cs2-circle", marks=pytest.mark.slow),  # each block compiles for 15-20 s
    pytest.param("robust-III", marks=pytest.mark.slow)])
def test_block_gives_the_bits_of_case_after_case(name):
    n = 40 if name in ("paper-I", "robust-III") else 20
    cases = _cases(name, n, 3.0)
    (i1, s1, c1, _), (i2, s2, c2, _), mod = _both(cases)
    assert n > mod.BLOCK  # slots are refilled, and at the end closed up
    assert _same(i1, i2) and _same(s1, s2) and _same(c1, c2)
    if name == "paper-I":  # runs left the block at different samples, for different reasons
        assert len(set(i1[:, I_STATUS])) >= 2 and len(set(i1[:, I_SAMPLES])) >= 5


def test_block_summaries_are_the_single_runs():
    cases = _cases("paper-I", 20, 2.0, seed=5)
    summaries = usvtrack.simulate_batch(cases, workers=1, chunk_size=20, vectorised=True)
    assert len({s["status"] for s in summaries}) >= 2
    for c, s in zip(cases, summaries, strict=True):
        assert {k: v for k, v in s.items() if k not in ("case", "changed")} == \
            usvtrack.simulate(c).summary


def test_block_does_not_depend_on_the_calls(monkeypatch):
    """Cut into calls of a few cases each, the rows give the same numbers."""
    cases = _cases("paper-I", 37, 1.0, seed=9)
    (_, (i1, s1, c1, _), _) = _both(cases)
    monkeypatch.setattr(batch, "MAX_CALL_SAMPLES", 5 * 1001)
    (_, (i2, s2, c2, _), _) = _both(cases)
    assert _same(i1, i2) and _same(s1, s2) and _same(c1, c2)


def test_the_default_takes_the_block_for_long_calls_only(monkeypatch):
    """``block=None``: the block from ``BLOCK_MIN_SAMPLES`` samples in a call on."""
    cases = _cases("paper-I", 3, 1.0)
    args, _key, _row = scenario_group(cases[0])
    P = np.array([scenario_group(c)[2] for c in cases])
    mod = loop_module(cases[0])
    calls: list[str] = []
    monkeypatch.setattr(mod, "run_block", lambda *a: calls.append("block"))
    monkeypatch.setattr(mod, "run_many", lambda *a: calls.append("many"))
    for limit in (3 * 1001, 3 * 1001 + 1):
        monkeypatch.setattr(batch, "BLOCK_MIN_SAMPLES", limit)
        run_rows(mod, args, P, cases[0])
    assert calls == ["block", "many"]


def test_a_single_case_block():
    cases = _cases("paper-I", 1, 1.0)
    (i1, s1, c1, _), (i2, s2, c2, _), _ = _both(cases)
    assert i1[0, I_STATUS] == OK
    assert _same(i1, i2) and _same(s1, s2) and _same(c1, c2)


def _cpu_has_avx2() -> bool:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            return " avx2" in f.read()
    except OSError:
        return False


@pytest.mark.slow  # compiles the paper's block afresh, in a cache of its own: 2 min on 2 cores
@pytest.mark.skipif(not _cpu_has_avx2(), reason="the vector width measured needs AVX2")
def test_the_block_loops_are_vectorised(tmp_path):
    """Compiled afresh (numba does not show the code of a cached function), the controllers'
    and the steps' loops of the paper's block hold packed double-precision instructions on
    256-bit or wider registers (``ymm``; ``zmm`` where LLVM's tuning for the host CPU picks
    AVX-512, as on AMD Zen 5): the SIMD lanes are real, not only the block layout."""
    code = (
        "import re, numpy as np\n"
        "from usvtrack.config import preset\n"
        "from usvtrack.sim.batch import run_rows\n"
        "from usvtrack.sim.compose import loop_module\n"
        "from usvtrack.sim.flat import scenario_group\n"
        "s = preset('paper-I'); s = s.replace(simulation=s.simulation.replace(T=0.01))\n"
        "args, _k, row = scenario_group(s)\n"
        "mod = loop_module(s)\n"
        "run_rows(mod, args, np.array([row] * 3), s, block=True)\n"
        "for f in (mod._controllers, mod._steps):\n"
        "    asm = f.inspect_asm(f.signatures[0])\n"
        "    print(len(re.findall(r'\\bv\\w+pd\\b[^\\n]*[yz]mm', asm)))\n")
    env = dict(os.environ, USVTRACK_CACHE_DIR=str(tmp_path))
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, check=True).stdout.split()
    assert len(out) == 2 and all(int(x) > 500 for x in out), out


def test_load_inverts_save_in_the_block_layout():
    from numba import njit

    from usvtrack.core.jit import load, n_numbers, save

    value = ((1.5, 2), (), (True, (-0.25, 7)))

    @njit
    def roundtrip(v, W, j):
        A = np.full(n_numbers(v) * W, np.nan)
        save(A, np.uint64(j), np.uint64(W), v)
        return load(v, A, np.uint64(j), np.uint64(W)), A

    got, A = roundtrip(value, 4, 2)
    assert got == value
    # number q of slot j at q*W + j: the other slots untouched
    np.testing.assert_array_equal(A[2::4], [1.5, 2.0, 1.0, -0.25, 7.0])
    assert np.isnan(np.delete(A, np.arange(2, A.size, 4))).all()


def test_an_inlined_twin_computes_what_its_kernel_does():
    from usvtrack.control import paper
    from usvtrack.core import jit, vmath
    from usvtrack.models.disturbance import sinusoid_stages

    pd = (0.7, 0.3, 1.1, 0.2, 0.4, 0.9)
    for t in (0.0, 0.37, 12.5):
        assert jit.inlined(sinusoid_stages)(t, 0.01, (), pd) == sinusoid_stages(t, 0.01, (), pd)
    twin = jit.inlined(paper.paper_step)
    assert twin is not paper.paper_step
    assert twin.py_func.__code__ is paper.paper_step.py_func.__code__
    # its calls go to twins, through a module's attribute too (paper calls funnel.transform)
    g = twin.py_func.__globals__
    assert g["funnel"].transform is jit.inlined(paper.funnel.transform)
    assert jit.inlined(vmath.exp) is vmath.exp  # a leaf stays a call, for LLVM's inliner
    assert jit.inlined(len) is len


@pytest.mark.slow  # a block of its own: 15-20 s to compile
def test_block_gives_the_bits_of_case_after_case_with_the_rbf_direct_sum():
    """A network of unequal widths is no lattice: its layout has 9 + 5m numbers, and the
    block compiles the direct sum (8) alone (usvtrack.control.rbf._is_lattice)."""
    cases = _cases("paper-I", 40, 3.0)
    w = cases[0].rbf.widths
    wide = tuple(x * (1.0 + 0.1 * j) for j, x in enumerate(w))
    cases = [c.replace(controller=c.controller.replace(widths=wide)) for c in cases]
    assert cases[0].rbf.lattice[0] == 0.0
    assert len(cases[0].rbf.kernel_params()) == 9 + 5 * cases[0].rbf.m
    (i1, s1, c1, _), (i2, s2, c2, _), _mod = _both(cases)
    assert _same(i1, i2) and _same(s1, s2) and _same(c1, c2)
