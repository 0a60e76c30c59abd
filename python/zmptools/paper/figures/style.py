"""What every figure of make paper shares: the rc style and the tire-skid line."""
from __future__ import annotations

from typing import Any

from matplotlib.axes import Axes

from ..scenario import SKID_HZ

STYLE: dict[str, Any] = {
    "font.size": 9, "axes.titlesize": 10, "axes.labelsize": 9, "legend.fontsize": 8,
    "axes.grid": True, "grid.alpha": 0.3, "figure.dpi": 150, "savefig.bbox": "tight",
    "lines.linewidth": 1.3,
}


def skid_line(ax: Axes, label: bool = True, bottom: bool = False) -> None:
    """The tire-skid threshold of the paper's Ref. [26], a dashed vertical line."""
    ax.axvline(SKID_HZ, color="k", ls="--", lw=1.1, zorder=4)
    if label:
        ax.text(SKID_HZ, 0.02 if bottom else 0.98, "Tire skid \nthreshold " if bottom else
                " Tire skid\n threshold", transform=ax.get_xaxis_transform(),
                va="bottom" if bottom else "top", ha="right" if bottom else "left",
                fontsize=7, zorder=5)
