"""A study's finished cases as the store takes them (:class:`Rows`), made where the cases ran."""

from __future__ import annotations

import json
import math
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from ..sim.result import KERNEL_NUMBERS

if TYPE_CHECKING:
    from .study import Study

__all__ = ["METRICS", "NUMBERS", "Rows", "row_names", "store_row", "sql_row", "sql_value",
           "sql_column"]

METRICS = ("status", "message", "t_end", "samples", "max_R_n", "rms_R_e_last_50s", "final_R_e",
           "transmissions_u", "transmissions_r", "transmissions_per_s_u",
           "transmissions_per_s_r", "effort_u", "effort_r", "saturated_s_u", "saturated_s_r",
           "iae", "itae", "total_variation_u", "total_variation_r", "settling_time",
           "rms_seen_position_error", "rms_seen_heading_error", "warnings", "failure")
#: the metrics that are numbers of :func:`usvtrack.sim.result.kernel_numbers`, in store order
NUMBERS = METRICS[2:-2]
if METRICS[:2] != ("status", "message") or METRICS[-2:] != ("warnings", "failure") \
        or set(NUMBERS) != set(KERNEL_NUMBERS):
    raise AssertionError("METRICS: status, message, the kernel's numbers, warnings, failure")


def row_names(study: Study) -> tuple[str, ...]:
    """The columns of a study's stored rows, in order."""
    return ("case_id", "idx", "seed", *study.columns, *METRICS, "wall_s")


class Rows(NamedTuple):
    """Finished cases as the store takes them: the column names, one tuple of SQL values per
    case (:func:`sql_value`, made in the worker), and how many did not end ``ok``."""

    names: tuple[str, ...]
    values: list[tuple]
    failed: int

    @classmethod
    def of(cls, rows: list[dict[str, Any]], names: tuple[str, ...]) -> Rows:
        return cls(names, [sql_row(r, names) for r in rows],
                   sum(r["status"] != "ok" for r in rows))

    def __len__(self) -> int:
        return len(self.values)

    def dicts(self) -> list[dict[str, Any]]:
        """The rows as dicts by column name (values as stored)."""
        return [dict(zip(self.names, v, strict=True)) for v in self.values]


def store_row(study: Study, k: int, values: dict[str, Any], summary: dict[str, Any],
              wall: float) -> dict[str, Any]:
    """Case ``k``'s row by column: its id, index and seed, its drawn ``values``, the
    :data:`METRICS` of its ``summary`` and its wall time."""
    return {"case_id": study.case_id(k), "idx": k, "seed": study.seed_label(k), **values,
            **{m: summary[m] for m in METRICS}, "wall_s": wall}


def sql_row(row: dict[str, Any], names: tuple[str, ...]) -> tuple:
    """A row by column as the store takes it: :func:`sql_value` of each of ``names``."""
    return tuple([sql_value(row.get(n)) for n in names])


def sql_value(v: Any) -> Any:
    """A row's value as SQLite takes it: a non-finite float as NULL, numpy scalars as Python
    numbers, dicts and lists as JSON."""
    t = type(v)
    if t is float:  # most values: tested first, by their exact type
        return v if math.isfinite(v) else None
    if t is int or t is str or v is None:
        return v
    return _sql_other(v)


def _sql_other(v: Any) -> Any:
    if isinstance(v, (dict, list)):
        return json.dumps(v)
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def sql_column(x: np.ndarray) -> list:
    """A column of numbers as SQLite takes them: :func:`sql_value` of each, at once."""
    out = x.tolist()
    if x.dtype.kind == "f" and not np.isfinite(x).all():
        out = [v if math.isfinite(v) else None for v in out]
    return out
