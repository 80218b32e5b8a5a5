"""The loop's chatter accounts against a second formulation: the same sums made in Python,
sample by sample, from the record of every sample's commands (docs/metrics.md).

The loop counts a window in a tuple and writes it to its array when the next window opens
and at the end of the run (``_chatter``, ``_flush`` in usvtrack.sim.loop); here every sample
is added to its window directly, the window of sample k being ``k·N_WINDOWS // (N + 1)``."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import usvtrack
from usvtrack.core.status import Status
from usvtrack.sim.layout import I_CMD_R, I_CMD_U, I_STATUS, N_CHATTER, N_WINDOWS
from usvtrack.sim.simulate import run_kernel

sys.path.insert(0, str(Path(__file__).parent / "plugins"))


def _accounts_from_record(tau: np.ndarray, N: int) -> np.ndarray:
    """``[window, (samples, sign changes, alternation, Σ|τ|, max|τ|)]`` of one channel whose
    commands at samples 0, 1, … are ``tau``, added in the loop's order."""
    out = np.zeros((N_WINDOWS, N_CHATTER))
    for k in range(1, len(tau)):
        w = (k * N_WINDOWS) // (N + 1)
        cur, prev = float(tau[k]), float(tau[k - 1])
        out[w, 0] += 1.0
        out[w, 3] += abs(cur)
        out[w, 4] = max(out[w, 4], abs(cur))
        if cur * prev < 0.0:
            out[w, 1] += 1.0
            out[w, 2] += 0.5 * abs(cur - prev)
    return out


def _check(s):
    rec, info, _sig, layout, chat = run_kernel(s, rows=s.simulation.n_steps + 1)
    names = list(layout.columns)
    N = s.simulation.n_steps
    for c, name in enumerate(("tau_u", "tau_r")):
        expected = _accounts_from_record(rec[:, names.index(name)], N)
        np.testing.assert_array_equal(chat[c], expected)
    return rec, info, chat


def _switching(T: float, Ts: float = 0.001, **params):
    s = usvtrack.paper_scenario("I").set("controller.name", "constructed:Chatter")
    s = s.replace(controller=s.controller.replace(**params),
                  simulation=s.simulation.replace(T=T, Ts=Ts, log_every=1))
    return s.set("quantizer.u.kind", "none").set("quantizer.r.kind", "none")


@pytest.mark.parametrize("T", [2.0, 0.0123, 0.005])
def test_a_switching_law_s_accounts_equal_the_record_s(T):
    """Sign changes at every sample; horizons of 2,001 samples (100 a window), 13 (fewer
    samples than windows: windows are skipped) and 6."""
    rec, _info, chat = _check(_switching(T, a0=0.01, rate=0.5))
    assert len(rec) == round(T / 0.001) + 1
    assert chat[0, :, 1].sum() == len(rec) - 1  # the law switches at every sample
    if len(rec) < N_WINDOWS:
        assert (chat[0, :, 0] == 0.0).any()  # some windows hold no sample


def test_the_paper_s_run_equals_its_record():
    s = usvtrack.paper_scenario("I")
    _check(s.replace(simulation=s.simulation.replace(T=5.0, log_every=1)))


@pytest.mark.parametrize("scenario, T, by_command", [("II", 40.0, False), ("IV", 50.0, True)])
def test_a_run_that_ends_early_counts_up_to_its_last_sample(scenario, T, by_command):
    """Scenario II diverges in its state (the sample is recorded, then the step blows up),
    IV by its command (beyond the divergence bound: the sample passed the controller's
    verdict, its commands are counted, and the run ends before the record). The accounts hold
    every sample up to the last one judged, no more."""
    s = usvtrack.paper_scenario(scenario)
    s = s.replace(simulation=s.simulation.replace(T=T, log_every=1))
    rec, info, _sig, layout, chat = run_kernel(s, rows=s.simulation.n_steps + 1)
    assert Status(int(info[I_STATUS])) == Status.DIVERGED and len(rec) < s.simulation.n_steps
    names = list(layout.columns)
    for c, (name, last) in enumerate((("tau_u", I_CMD_U), ("tau_r", I_CMD_R))):
        tau = rec[:, names.index(name)]
        if by_command:  # the last command judged, never recorded
            tau = np.append(tau, info[last])
        np.testing.assert_array_equal(chat[c], _accounts_from_record(tau, s.simulation.n_steps))
