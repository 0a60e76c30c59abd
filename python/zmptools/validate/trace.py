"""zmp-validate trace: the yZMP time traces of one evasive manoeuvre on
both models (the paper's Fig. 6 style)."""
from __future__ import annotations

import math
from pathlib import Path

from .. import lib as z
from .linear import linear_run
from .maneuver import Maneuver
from .multibody import MbRunner


def draw_trace(v: z.Vehicle, runner: MbRunner, m: Maneuver, preview: float,
               path: str | Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    prof = m.profile(runner.params.steering.v_max)
    fig, axs = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    for ax, strat, name in ((axs[0], z.STRATEGY_RETURN, "(a) with correction #1, T = %.2f s" % preview),
                            (axs[1], z.STRATEGY_NONE, "(b) without correction")):
        lin = linear_run(v, prof, strategy=strat, preview=preview, speed=runner.speed,
                         bank=runner.bank, dt=runner.dt)
        r = runner.run(prof, strategy=strat, preview=preview)
        ax.plot(lin["t"], lin["yzmp"], "b-", label="linear yZMP")
        ax.plot(lin["t"], lin["yzmp_preview"], "b--", label="linear yZMP(t+T)")
        ax.plot(r.t, r.yzmp, "r-", label="multibody yZMP (tire loads)")
        ax.plot(r.t, r.yzmp_preview, "r--", label="rows(T) on multibody state")
        ax.plot(r.t, r.min_load, "g:", label="multibody min F_z / F_z,static")
        for y in (1, -1):
            ax.axhline(y, color="k", lw=0.5)
        if r.t_lift >= 0:
            ax.axvline(r.t_lift, color="r", lw=0.6)
        ax.set_title(name)
        ax.set_ylabel("normalised yZMP")
        ax.set_ylim(-3, 3)
        ax.legend(fontsize=7, loc="lower left")
    axs[1].set_xlabel("t (s)")
    fig.suptitle("%s, VW Vanagon %.1f m/s, bank %g deg" % (m.label, runner.speed,
                                                        math.degrees(runner.bank)))
    fig.savefig(path, dpi=120)
    plt.close(fig)

