"""Tables as CSV and as booktabs LaTeX, ready to paste into a paper."""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

__all__ = ["write_table", "latex_table"]

_TEX_SPECIAL = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#",
                "_": r"\_", "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}",
                "^": r"\textasciicircum{}"}


def _tex(v: Any) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "--"
    if isinstance(v, float):
        return f"{v:.4g}"
    return "".join(_TEX_SPECIAL.get(c, c) for c in str(v))


def latex_table(rows: Sequence[dict[str, Any]], columns: Sequence[str],
                caption: str = "") -> str:
    """A booktabs ``tabular`` inside a ``table`` (needs ``\\usepackage{booktabs}``)."""
    align = "".join("r" if all(isinstance(r.get(c), (int, float)) or r.get(c) is None
                               for r in rows) else "l" for c in columns)
    L = [r"\begin{table}[t]", r"\centering"]
    if caption:
        L.append(rf"\caption{{{_tex(caption)}}}")
    L += [rf"\begin{{tabular}}{{{align}}}", r"\toprule",
          " & ".join(_tex(c) for c in columns) + r" \\", r"\midrule"]
    L += [" & ".join(_tex(r.get(c)) for c in columns) + r" \\" for r in rows]
    L += [r"\bottomrule", r"\end{tabular}", r"\end{table}"]
    return "\n".join(L) + "\n"


def write_table(rows: Sequence[dict[str, Any]], columns: Sequence[str], stem: str | Path,
                caption: str = "") -> tuple[Path, Path]:
    """Write ``stem.csv`` and ``stem.tex``; returns both paths."""
    stem = Path(stem)
    csv_path, tex_path = stem.with_suffix(".csv"), stem.with_suffix(".tex")
    with open(csv_path, "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=list(columns), extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    tex_path.write_text(latex_table(rows, columns, caption), encoding="utf-8")
    return csv_path, tex_path
