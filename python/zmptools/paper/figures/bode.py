"""Fig. 9: the Bode plot from steering to yZMP."""
from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from .style import skid_line

from ..csvdata import Cols


def fig_bode(cols: Cols, preview: float, path: Path) -> None:
    """Fig. 9: frequency response from steering to current and previewed yZMP."""
    fig, (am, ap) = plt.subplots(2, 1, figsize=(5.6, 4.6), sharex=True)
    f = cols["freq_hz"]
    am.semilogx(f, 20 * np.log10(cols["mag_now"]), color="C0", label="current $y_{ZMP}$")
    am.semilogx(f, 20 * np.log10(cols["mag_preview"]), color="C1", ls="--",
                label=f"previewed $y_{{ZMP}}$ (T = {preview:.2f} s)")
    ap.semilogx(f, cols["phase_now_deg"], color="C0")
    ap.semilogx(f, cols["phase_preview_deg"], color="C1", ls="--")
    for ax in (am, ap):
        skid_line(ax, label=ax is am)
    am.set(ylabel="magnitude (dB, normalised $y_{ZMP}$/rad)",
           title="Fig. 9: Bode plot, steering angle to $y_{ZMP}$ (26.8 m/s)")
    ap.set(xlabel="frequency (Hz)", ylabel="phase (deg)")
    am.legend(loc="lower left")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
