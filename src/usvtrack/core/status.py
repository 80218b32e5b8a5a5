"""Run statuses and failure details: the one table of what a run's end can mean.

Kernels return the plain integer codes (``OK``, ``PP_VIOLATED`` …, ``D_*``); Python code reads
them through :class:`Status` and :class:`Detail`, whose ``message`` says what each means.
Components may declare failure details of their own with codes from ``D_COMPONENT`` on.
"""

from __future__ import annotations

from enum import IntEnum

__all__ = ["Status", "Detail", "OK", "PP_VIOLATED", "SINGULAR", "DIVERGED", "ERROR",
           "SATURATED", "INFEASIBLE", "LEGACY_LABELS", "status_label", "D_NONE", "D_RN",
           "D_JUMP", "JUMP_RN", "JUMP_SPEED_FACTOR",
           "D_TAU", "D_STATE", "D_BOUND", "D_EST", "D_COMMAND", "D_SATURATED", "D_COMPONENT",
           "SAT_WINDOW", "RN_NEAR"]


class Status(IntEnum):
    """How a run ended."""

    OK = 0
    PP_VIOLATED = 1
    SINGULAR = 2
    DIVERGED = 3
    ERROR = 4
    #: the bound lost with the forces at their limits (earlier versions called it
    #: ``infeasible``; the code is the same)
    SATURATED = 5
    #: proven: no admissible input keeps the bound (a certificate says so); a verdict of the
    #: feasibility oracle, never of a run, which cannot prove it
    INFEASIBLE = 6

    @property
    def label(self) -> str:
        """The status as written in summaries (``ok``, ``pp_violated`` …)."""
        return self.name.lower()

    @classmethod
    def of_label(cls, label: str) -> Status:
        """The status a stored label names, older labels included (:data:`LEGACY_LABELS`)."""
        return cls[status_label(label).upper()]

    @property
    def message(self) -> str:
        """What the status means."""
        return _STATUS_MESSAGES[self]


_STATUS_MESSAGES = {
    Status.OK: "the horizon was completed with the prescribed bound kept",
    Status.PP_VIOLATED: "the position error reached the prescribed bound b1(t)",
    Status.SINGULAR: "a control law met a division by (nearly) zero",
    Status.DIVERGED: "a state, estimate or command became non-finite or exceeded the "
                     "divergence bound",
    Status.ERROR: "a study's case raised an error before or while running (its message "
                  "records it); no run status exists",
    Status.SATURATED: "the bound was lost with the forces at their limits: the actuator or "
                      "thrusters had been limiting them for SAT_WINDOW s when R_e reached the "
                      "bound, or the command ran away near it (whether any admissible input "
                      "could have kept it is not known from a run: a law that runs away "
                      "reaches the limits too)",
    Status.INFEASIBLE: "proven: no input inside the limits keeps the bound (a certificate "
                       "says why)",
}

#: labels of earlier versions, as stored in their summaries and study stores, and what they
#: are now: an earlier run's ``infeasible`` was a bound lost under saturation, never a proof
LEGACY_LABELS = {"infeasible": "saturated"}


def status_label(label: str) -> str:
    """A run's status label as this version names it (an older store's or summary's label
    read through :data:`LEGACY_LABELS`)."""
    return LEGACY_LABELS.get(label, label)


class Detail(IntEnum):
    """Which quantity ended a failed run (loop-level details)."""

    NONE = 0
    RN = 1
    TAU = 3
    STATE = 4
    BOUND = 5
    EST = 6
    JUMP = 7
    COMMAND = 8
    SATURATED = 9

    @property
    def message(self) -> str:
        """The reason, in words."""
        return _DETAIL_MESSAGES[self]


_DETAIL_MESSAGES = {
    Detail.NONE: "",
    Detail.RN: "R_n = R_e/b1 reached 1",
    Detail.TAU: "the command became non-finite",
    Detail.STATE: "the plant state became non-finite",
    Detail.BOUND: "a velocity exceeded simulation.divergence_bound",
    Detail.EST: "a filter state or adaptive estimate became non-finite",
    Detail.JUMP: "the state blew up: R_n jumped past 1 within one sample",
    Detail.COMMAND: "the command exceeded simulation.divergence_bound (the vessel's velocities "
                    "stayed within it)",
    Detail.SATURATED: "R_e reached the bound (or the command ran away near it) while the forces "
                      "had been at their limits for SAT_WINDOW s",
}

OK, PP_VIOLATED, SINGULAR, DIVERGED, ERROR, SATURATED, INFEASIBLE = (int(s) for s in Status)
(D_NONE, D_RN, D_TAU, D_STATE, D_BOUND, D_EST, D_JUMP, D_COMMAND,
 D_SATURATED) = (int(d) for d in Detail)
#: a failure at the bound is ``infeasible`` when the forces had been limited for this long
SAT_WINDOW = 1.0
#: … and R_n had come this near the bound (a runaway command far inside it is a divergence)
RN_NEAR = 0.9
#: a bound crossing is a blow-up, not a crossing, when R_n rose by more than this in one sample
#: while the speed exceeded JUMP_SPEED_FACTOR times the reference's (and at least 0.1 m/s)
JUMP_RN = 0.25
JUMP_SPEED_FACTOR = 10.0
#: first code of a component's own failure details
D_COMPONENT = 16
