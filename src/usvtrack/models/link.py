"""The controller-to-thruster link: what the thrusters receive of the sent values.

* ``ideal`` — everything sent arrives in the same sample (the paper's assumption).
* ``lossy`` — a network link: every packet arrives ``delay`` control samples after it was sent,
  or is lost with probability ``dropout`` (independently, drawn from a counter-based generator
  of ``(seed, k)`` so that a case gives the same bits alone, in a batch and on Dask). A packet
  carries both channels' sent values. With ``packets = "on-change"`` (default) a packet is sent
  only at a transmission (a sent value changed: the event-triggered link the HLQ is designed
  for, whose traffic the loop counts); with ``"every-sample"`` one is sent at every sample. The
  thrusters keep the last values that arrived (zero before the first); a lost packet of an
  event-triggered link therefore leaves the thrusters at the older value until the next change.
  Networked-control models of this kind: Hespanha, Naghshtabrizi & Xu, *Proc. IEEE* 95(1), 2007.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.component import Link
from ..core.jit import kernel
from ..core.kernels import no_state
from ..core.params import Params, param
from .gauss_markov import uniform

__all__ = ["IdealLink", "IdealLinkParams", "LossyLink", "LossyLinkParams", "MAX_DELAY"]

#: the longest delay, in control samples
MAX_DELAY = 100_000
PACKETS = ("on-change", "every-sample")


@dataclass(frozen=True)
class IdealLinkParams(Params):
    """The ideal link has no parameters."""

    section = "link"

    def to_array(self) -> np.ndarray:
        return np.zeros(0)


@kernel
def ideal_step(k, Qu, Qr, changed, state, p):
    """Everything sent arrives at once."""
    return Qu, Qr, (), state


class IdealLink(Link):
    """What is sent arrives in the same sample."""

    name = "ideal"
    description = "everything sent arrives in the same sample (the paper's assumption)"
    source = "-"
    params_class = IdealLinkParams
    kernels = {"init": no_state, "step": ideal_step}


@dataclass(frozen=True)
class LossyLinkParams(Params):
    """Delay, packet loss and the seed of a networked link."""

    section = "link"
    delay: int = param(0, lo=0, hi=MAX_DELAY, kind=int, unit="samples",
                       doc="transport delay in whole control samples")
    dropout: float = param(0.0, lo=0.0, hi=1.0, hi_open=True,
                           doc="probability that a packet is lost")
    packets: str = param("on-change", kind=str, choices=PACKETS,
                         doc="when a packet is sent: at a transmission or at every sample")
    seed: int = param(0, lo=0, hi=2**63 - 1, kind=int, doc="seed of the losses")

    def to_array(self) -> np.ndarray:
        """Kernel layout: delay, dropout, every-sample flag, the seed as two 32-bit halves."""
        return np.array([float(self.delay), self.dropout, float(self.packets == "every-sample"),
                         float(self.seed & 0xFFFFFFFF), float(self.seed >> 32)])


@kernel
def lossy_init(p):
    """Nothing received yet: the held values, and a ring of ``delay + 1`` slots
    ``(Q_u, Q_r, arrives)``."""
    return (0.0, 0.0, np.zeros((int(p[0]) + 1, 3)))


@kernel
def lossy_step(k, Qu, Qr, changed, state, p):
    """Sample ``k``: put this sample's packet (if one is sent and not lost) in the ring, take
    out the one sent ``delay`` samples ago."""
    R_u, R_r, ring = state
    d = int(p[0])
    seed = int(p[3]) + int(p[4]) * 4294967296
    sent = changed or p[2] > 0.5
    arrives = sent and uniform(seed, k, 0) >= p[1]
    slot = ring[k % (d + 1)]
    slot[0], slot[1], slot[2] = Qu, Qr, 1.0 if arrives else 0.0
    if k >= d:
        old = ring[(k - d) % (d + 1)]
        if old[2] > 0.5:
            R_u, R_r = old[0], old[1]
    lost = 1.0 if sent and not arrives else 0.0
    return R_u, R_r, (R_u, R_r, lost), (R_u, R_r, ring)


class LossyLink(Link):
    """Delay and seeded packet loss; the received values are recorded."""

    name = "lossy"
    description = "delay in samples and seeded packet loss (event-triggered or periodic packets)"
    source = "Hespanha, Naghshtabrizi & Xu, Proc. IEEE 95(1) 2007 (networked control)"
    params_class = LossyLinkParams
    signal_names = ("recv_tau_u", "recv_tau_r", "packet_lost")
    kernels = {"init": lossy_init, "step": lossy_step}
