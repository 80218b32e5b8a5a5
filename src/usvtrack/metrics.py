"""Summary metrics of a run, and metrics computed from recorded signals."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["summarize", "rms", "transmission_rate", "SUMMARY_KEYS"]

#: keys of every summary (and of ``summary.json``), in order
SUMMARY_KEYS = ("scenario", "status", "message", "t_end", "samples", "max_R_n",
                "rms_R_e_last_50s", "final_R_e", "transmissions_u", "transmissions_r",
                "transmissions_per_s_u", "transmissions_per_s_r", "unquantized_per_s",
                "quantizer_u", "quantizer_r", "controller", "failure")


def summarize(config: Any, *, status: str, message: str, t_end: float, samples: int,
              max_R_n: float, rms_R_e_last_50s: float | None, transmissions_u: int,
              transmissions_r: int, final_R_e: float | None, failure: dict | None
              ) -> dict[str, Any]:
    """The summary of a run; every figure is over every control sample, not the record.

    ``rms_R_e_last_50s`` is the RMS of ``R_e`` over the samples of the last 50 s of the horizon
    (``None`` if the run ended before that window began). Transmissions count the samples at
    which a quantizer's output differs from the previous sample's; the rates divide by the
    duration actually simulated, ``samples · Ts``. ``unquantized_per_s = 1/Ts`` is the rate of a
    link that sends every sample.
    """
    Ts = config.simulation.Ts
    dur = samples * Ts
    return {
        "scenario": config.name,
        "status": status,
        "message": message,
        "t_end": t_end,
        "samples": samples,
        "max_R_n": max_R_n,
        "rms_R_e_last_50s": rms_R_e_last_50s,
        "final_R_e": final_R_e,
        "transmissions_u": transmissions_u,
        "transmissions_r": transmissions_r,
        "transmissions_per_s_u": transmissions_u / dur if dur > 0 else None,
        "transmissions_per_s_r": transmissions_r / dur if dur > 0 else None,
        "unquantized_per_s": 1.0 / Ts,
        "quantizer_u": config.quantizer_u.kind,
        "quantizer_r": config.quantizer_r.kind,
        "controller": config.controller_name,
        "failure": failure,
    }


def rms(x: np.ndarray) -> float:
    """Root mean square."""
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x * x))) if x.size else float("nan")


def transmission_rate(q: np.ndarray, dt: float) -> float:
    """Changes per second of a sampled quantizer output (first sample compared with 0)."""
    from .quantizer import transmissions

    q = np.asarray(q, dtype=float)
    return transmissions(q) / (q.size * dt) if q.size else float("nan")
