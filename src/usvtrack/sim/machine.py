"""The closed loop's sample driven from Python, through the compiled kernels of the loop.

* :class:`LoopMachine` — the world of a scenario advanced by a command from outside (a learning
  agent, a Python-level controller at its own rate, a co-simulation): each sample is the one of
  :func:`usvtrack.simulate` (:func:`usvtrack.sim.loop.env_advance`: the same verdicts, actuator,
  quantizers, link, thrusters and RK4 hold), with the command in the controller's place.
* :class:`ControllerMachine` — a scenario's own law as a Python state machine over explicit
  state tuples: the controller's phase of the sample (:func:`usvtrack.sim.loop._control`). With
  a :class:`LoopMachine` it runs the loop of :func:`usvtrack.simulate` sample by sample from
  Python (tests/test_one_sample.py), which is how a law is checked as a policy.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from ..core.status import Status
from .compose import loop_module
from .simulate import kernel_args

__all__ = ["ControllerMachine", "LoopMachine", "Held", "Decision"]


class Held(NamedTuple):
    """What :meth:`LoopMachine.hold` did: the status at the sample reached (``Status.OK`` or
    what ended the run there), the detail code, and over the held samples the transmissions, the
    control effort ``∫X², ∫N²`` and the saturated samples per channel."""

    status: Status
    detail: int
    transmissions: tuple[int, int]
    effort: tuple[float, float]
    saturated: tuple[int, int]


class Decision(NamedTuple):
    """A law's output at one sample: its status and detail codes, the commands, its signals
    (in the order of ``signal_names``) and its next state; what the scenario's sensor showed it
    (the sensor's signals, the measured state first) and the sensor's next state."""

    status: int
    detail: int
    tau_u: float
    tau_r: float
    signals: tuple[float, ...]
    next_state: tuple[float, ...]
    seen: tuple[float, ...] = ()
    sensor_state: tuple = ()


class LoopMachine:
    """A scenario's world advanced by commands from outside.

    Parameters
    ----------
    scenario : Scenario
        The vessel, reference, disturbance, actuator, quantizers, link and thrusters; of the
        controller slot only whether the bound ends the run (``stop_at_bound``).
    stop_at_bound : bool, optional
        End the run when R_n reaches 1 (default: as the scenario's controller declares).
    """

    def __init__(self, scenario: Any, stop_at_bound: bool | None = None) -> None:
        self.scenario = scenario
        self.loop = loop_module(scenario)
        self.args = kernel_args(scenario)
        if stop_at_bound is not None:
            self.args = self.args._replace(case=self.args.case._replace(
                stop_at_bound=bool(stop_at_bound)))
        self.stop_at_bound = self.args.case.stop_at_bound
        self.k = 0
        self.state: Any = None

    def reset(self, eta_nu0: tuple[float, ...] | None = None) -> None:
        """Start at t = 0 from ``eta_nu0`` (default: the scenario's initial state)."""
        case = self.args.case
        eta_nu0 = case.eta_nu0 if eta_nu0 is None else tuple(float(v) for v in eta_nu0)
        self.state = self.loop.env_init(eta_nu0, case, self.args.Ts)
        self.k = 0

    @property
    def xs(self) -> tuple[float, ...]:
        """The integrated state ``(x, y, ψ, u, v, r, η_d)`` at the current sample."""
        return self.state[0]

    @property
    def t(self) -> float:
        """The time of the current sample [s]."""
        return self.k * self.args.Ts

    def hold(self, tau_u: float, tau_r: float, n: int = 1, *, status: int = 0, detail: int = 0,
             next_state: tuple[float, ...] = ()) -> Held:
        """Hold the command over the next ``n`` samples (fewer at the horizon or when the run
        ends); the machine is then at the sample reached. A controller outside the loop may
        pass its own ``status`` and ``detail`` codes (:class:`usvtrack.Status`) and its
        ``next_state``, judged as the loop judges a law's (a non-finite state ends the run)."""
        if self.state is None:
            raise RuntimeError("call reset() before hold()")
        a = self.args
        command = (int(status), int(detail), float(tau_u), float(tau_r),
                   tuple(float(v) for v in next_state))
        self.k, self.state, st, det, trans, effort, sat = self.loop.env_advance(
            self.k, int(n), self.state, command, a.case, a.Ts, a.N, a.k_win)
        return Held(Status(st), int(det), trans, effort, sat)


class ControllerMachine:
    """``init(t, xs) -> state``; ``step(t, Ts, xs, state) -> ((τ_u, τ_r), next, signals,
    status)``, with ``xs`` the 9 integrated values ``(x, y, ψ, u, v, r, η_d)``: the controller's
    phase of the loop's sample (:func:`usvtrack.sim.loop._control`: the reference's output, the
    position error (10), the bound (15), the scenario's sensor and the law), compiled. The
    sensor's state is explicit too: :meth:`decide` takes it (``sensor_state``, default the
    sensor's state at t = 0) and returns the next one; with the ideal sensor it is empty.

    Parameters
    ----------
    scenario : Scenario
        Provides the controller, its nominal model, the reference and the bound.
    """

    def __init__(self, scenario: Any) -> None:
        self.scenario = scenario
        self.component = scenario.component("controller")
        self.loop = loop_module(scenario)
        args = kernel_args(scenario)
        self.case, self.Ts = args.case, args.Ts

    def init(self, t: float, xs) -> np.ndarray:
        """Controller state at time ``t`` (from what the sensor shows at t, in its state at
        t = 0)."""
        xs = tuple(float(v) for v in xs)
        c = self.case
        ref, eta_nu, track = self.loop._measure(float(t), xs, c.parts.reference, c.pf)
        k = self._sample(t)
        eta_m, track_m, _seen, _ss = self.loop._seen(k, self.Ts, eta_nu, ref, track,
                                                     self.sensor_start(), self._pse)
        _status, _detail, cs = self.component.kernel("init")(float(t), eta_m, ref, track_m, c.pm,
                                                             c.parts.controller)
        return np.array(cs, dtype=float)

    def sensor_start(self):
        """The state of what the law reads at t = 0: ``(sensor state, estimator state)``."""
        P = self.case.parts
        return (self.loop.sensor_init(P.sensor), self.loop.estimator_init(P.estimator))

    @property
    def _pse(self):
        return self.case.parts.sensor, self.case.parts.estimator

    def _sample(self, t: float) -> int:
        return int(round(float(t) / self.Ts))

    def decide(self, t: float, Ts: float, xs, cs, sensor_state=None) -> Decision:
        """The law at one sample, everything it returns (:class:`Decision`); ``sensor_state``
        is the sensor's (default: its state at t = 0), the next one is in the decision."""
        c = self.case
        ss = self.sensor_start() if sensor_state is None else sensor_state
        out = self.loop._control(
            self._sample(t), float(t), float(Ts), tuple(float(v) for v in xs),
            tuple(float(v) for v in cs), ss, c.parts.reference, c.parts.controller, self._pse,
            c.pm, c.pf)
        status, detail, tau_u, tau_r, sig, nxt, _eta_m, seen, ss_next = out[3:]
        return Decision(int(status), int(detail), tau_u, tau_r, tuple(sig), tuple(nxt),
                        tuple(seen), ss_next)

    def step(self, t: float, Ts: float, xs, cs):
        """One sample: returns ``((τ_u, τ_r), next_state, signals, status)``; ``signals`` maps
        the controller's signal names to values, ``status`` is ``"ok"``, ``"singular"`` … (the
        law's own; the bound is judged by the loop). For a sensor without state (ideal,
        Gaussian); :meth:`decide` carries a sensor's state."""
        if self.sensor_start() != ((), ()):
            raise ValueError(f"the sensor {self.scenario.component_name('sensor')!r} has a "
                             "state: use decide(t, Ts, xs, cs, sensor_state), which returns the "
                             "next one")
        d = self.decide(t, Ts, xs, cs)
        return ((d.tau_u, d.tau_r), np.array(d.next_state, dtype=float),
                dict(zip(self.component.signal_names, d.signals, strict=True)),
                Status(d.status).label)
