"""The figures of make paper, one module per figure family; make_figures
draws them all.  The Agg backend is chosen here, before any module of the
package imports pyplot."""
from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, cast

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after the backend is chosen)

from ..collect import Data  # noqa: E402
from ..csvdata import driver_side, point_preview  # noqa: E402
from ..scenario import BODE_PREVIEW, EXAMPLE  # noqa: E402
from .bode import fig_bode  # noqa: E402
from .brake import fig_brake  # noqa: E402
from .brake_steer import fig_brake_steer  # noqa: E402
from .contours import fig_contours  # noqa: E402
from .lines import fig_lines  # noqa: E402
from .moose import fig_moose  # noqa: E402
from .mpc import fig_mpc  # noqa: E402
from .peaks import fig_peaks  # noqa: E402
from .sim import fig_sim  # noqa: E402
from .speed import fig_speed  # noqa: E402
from .ssf import fig_ssf  # noqa: E402
from .standard import fig_standard  # noqa: E402
from .style import STYLE  # noqa: E402


def make_figures(d: Data, out: Path, dpi: int = 150) -> dict[str, str]:
    """Every figure into OUT; returns figure key -> file name."""
    plt.rcParams.update(cast(Any, STYLE))   # keys the stubs list as literals
    plt.rcParams["figure.dpi"] = dpi
    figs: dict[str, str] = {}

    def save(key: str, fname: str, fn: Callable[..., None], *args: Any) -> None:
        fn(*args, out / fname)
        figs[key] = fname

    for m in (1, 2):
        a, f = EXAMPLE
        t, _ = point_preview(d.points[f"example{m}"], a, f)
        save(f"peaks{m}", f"fig{5 if m == 1 else 11:02d}_peaks_m{m}.png", fig_peaks, d.peaks[m], t, m,
             d.sides.get(m), driver_side(d.sims[(m, False)]))
        save(f"sim{m}", f"fig{6 if m == 1 else 12:02d}_sim_m{m}.png", fig_sim, d.sims[(m, True)],
             d.sims[(m, False)], d.sim_preview[m], m)
    g = d.grids
    save("lines1", "fig07_lines_m1.png", fig_lines, g["grid1"], 1, None)
    save("contour1", "fig08_contour_m1.png", fig_contours, [(g["grid1"], "linear roll model")],
         "Fig. 8: minimum preview (s), corrective steering #1", )
    save("bode", "fig09_bode.png", fig_bode, d.bode, BODE_PREVIEW)
    save("lines2", "fig13_lines_m2.png", fig_lines, g["grid2"], 2, None)
    save("contour2", "fig14_contour_m2.png", fig_contours, [(g["grid2"], "linear roll model")],
         "Fig. 14: minimum preview (s), corrective steering #2")
    save("speed", "fig15_speed.png", fig_speed, d.speed["nolag"], d.speed["lag"])
    s = {v: d.ssf[v][0] for v in d.ssf}
    save("cg", "fig16_contour_cg.png", fig_contours,
         [(g["grid1_v2"], f"(a) variation #2, SSF {s['v2']:.3f}"),
          (g["grid1_v3"], f"(b) variation #3, SSF {s['v3']:.3f}")],
         "Fig. 16: minimum preview (s), lowered CG, corrective steering #1")
    save("ssf", "fig17_ssf.png", fig_ssf, d.ssf)
    save("bank", "fig18_contour_bank.png", fig_contours,
         [(g["grid1_bank0"], "(a) bank 0°"), (g["grid1_bank4"], "(b) bank 4°")],
         "Fig. 18: minimum preview (s), corrective steering #1")
    save("trim", "fig08_zero_vs_trim.png", fig_contours,
         [(g["grid1"], "(a) zero initial state (the paper's)"),
          (g["grid1_trim"], "(b) straight-line trim on the bank")],
         "Fig. 8 grid, zero vs trim initial state (corrective steering #1)")
    save("lag", "fig07_lag_m1.png", fig_lines, g["grid1_lag"], 1,
         "Fig. 7 with tire lag: minimum preview, corrective steering #1")
    if d.standard:
        save("standard", "std_fishhook_sine_dwell.png", fig_standard, d.standard)
    if d.mpc_compare is not None and d.mpc_horizon is not None:
        save("mpc", "mpc_vs_correction1.png", fig_mpc, d.mpc_compare, d.mpc_horizon)
    if d.brake is not None and d.brake_cols is not None:
        save("brake", "brake_vs_correction1.png", fig_brake, d.brake, d.brake_cols,
             g["grid1"])
    if (d.bs_compare is not None and d.bs_horizon is not None and d.mpc_compare is not None
            and d.mpc_horizon is not None):
        save("brake_steer", "brake_steer_vs_steering.png", fig_brake_steer, d.bs_compare,
             d.mpc_compare, d.bs_horizon, d.mpc_horizon)
    if d.moose:
        save("moose", "fig19_moose_70.png", fig_moose, d.moose[True], d.moose[False],
             d.moose["lanes"])
    return figs
