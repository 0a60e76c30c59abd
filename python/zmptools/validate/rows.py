"""How zmp-validate writes its rows: CSV, and a number or "-"."""
from __future__ import annotations

import csv
import math


def write_csv(rows, f):
    keys = list(dict.fromkeys(k for r in rows for k in r))
    w = csv.DictWriter(f, fieldnames=keys)
    w.writeheader()
    w.writerows(rows)



def fmt(x, spec=".3f"):
    return "-" if isinstance(x, float) and (math.isnan(x) or x < 0) else format(x, spec)

