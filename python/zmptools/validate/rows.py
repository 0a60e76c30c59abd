"""How zmp-validate writes its rows: CSV, and a number or "-"."""
from __future__ import annotations

import csv
import math
from typing import IO, Any

# One row of a table: column name to value, in the order written.
Row = dict[str, Any]


def write_csv(rows: list[Row], f: IO[str]) -> None:
    keys = list(dict.fromkeys(k for r in rows for k in r))
    w = csv.DictWriter(f, fieldnames=keys)
    w.writeheader()
    w.writerows(rows)


def fmt(x: float, spec: str = ".3f") -> str:
    return "-" if isinstance(x, float) and (math.isnan(x) or x < 0) else format(x, spec)

