"""The moose test (ISO 3888-2) with and without the correction."""
from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from ..csvdata import Cols


def fig_moose(on: Cols, off: Cols, lanes: list[Any], path: Path) -> None:
    """The moose test with and without zmpd's correction: (a) the path
    through the ISO 3888-2 gates, (b) the current yZMP."""
    fig, (a, b) = plt.subplots(2, 1, figsize=(7.5, 5.2))
    for ln in lanes:
        for y in (ln.y_left, ln.y_right):
            a.plot([ln.x0, ln.x1], [y, y], color="C1", lw=2.2, solid_capstyle="butt")
    for cols, label, c in ((off, "driver alone", "C3"), (on, "with correction #1 (T = 0.4 s)", "C0")):
        a.plot(cols["X_m"], cols["Y_m"], color=c, label=label)
        b.plot(cols["t_s"], cols["yzmp_now"], color=c, label=label)
    a.set_xlim(0, max(ln.x1 for ln in lanes) + 25)
    a.invert_yaxis()   # Y to the right (SAE): the lane change goes left, drawn up
    a.set_xlabel("X (m)")
    a.set_ylabel("Y (m), right +")
    a.set_title("(a) path through the cone gates")
    a.legend(loc="lower right")
    for s_ in (1, -1):
        b.axhline(s_, color="k", lw=0.8, ls="--")
    trig = np.flatnonzero(np.asarray(on["state"]) != 0)
    if trig.size:
        b.axvline(on["t_s"][trig[0]], color="0.4", ls=":", lw=0.9)
    b.set_xlabel("time (s)")
    b.set_ylabel("normalised $y_{ZMP}$")
    b.set_title("(b) current yZMP")
    fig.suptitle("ISO 3888-2 moose test at 70 km/h, GMC truck, preview driver", y=1.0)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
