"""The multibody vehicle's minimum preview for correction #1 (a downward
scan; the linear model's search is the library's)."""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from .. import lib as z
from .. import mb
from .maneuver import Maneuver
from .multibody import MbRunner
from .settings import PREVIEW_MAX, PREVIEW_STEP, SCAN_COARSE, SCAN_TOP


def mb_min_preview(runner: MbRunner, amplitude: float, frequency: float,
                   rate_limit: float) -> dict[str, Any]:
    """Smallest preview on the 0.01 s lattice from which on correction #1
    keeps every multibody tire above 2.5 % of its static load.

    Not the paper's upward scan: on the multibody model the trigger instant
    is not monotonic in the preview (the linear rows see a saturated-tire
    state), so near the lift threshold a short preview can prevent lift
    while longer ones up to ~0.15 s do not.  A horizon that works only by
    that accident is no design value, so the search scans DOWN from
    SCAN_TOP, first in 0.05 s then in 0.01 s steps, and reports the last
    preview before the first failure; passes_at_zero flags the accident.
    The driver-only run is simulated once and kept; a corrected run restarts
    from its state at the trigger instant."""
    prof = Maneuver("evasive", math.degrees(amplitude), frequency).profile(rate_limit)
    dt = runner.dt
    veh = runner.vehicle()
    corr = 0.5 / frequency
    n = int(math.floor((z.profile_end(prof) + 2 * corr + 3.0) / dt + 0.5)) + 1
    snaps, xs, us = [], [], []
    lifted = False
    sims = 1
    for k in range(n):
        snaps.append((list(veh.x), veh.t))
        xs.append(veh.linear_state())
        us.append(veh.steer)
        if veh.min_load_fraction() < mb.LIFT_FRACTION:
            lifted = True
            break
        veh.step(z.profile_eval(prof, (k + 1) * dt))
    clipped = veh.stats.clipped       # the driver's input, up to the lift
    base = {"simulations": sims, "clipped": clipped, "passes_at_zero": False}
    if not lifted:
        return dict(base, status="no-rollover", min_preview=-1.0)
    X = np.array(xs)
    U = np.array(us)
    cache: dict[int, bool] = {}

    def prevented(ip: int) -> bool:
        if ip in cache:
            return cache[ip]
        r = runner.rows(ip * PREVIEW_STEP)
        kx = np.array(r.kx[:6])
        yp = (X @ kx + U * r.ku[0] + runner.bank * (r.ku[1] + r.h_bank)) * runner.inv_ht
        over = np.nonzero(np.abs(yp) >= 1.0)[0]
        if over.size == 0:
            cache[ip] = False      # no trigger before the lift
            return False
        k = int(over[0])
        v2 = runner.vehicle()
        v2.x, v2.t = list(snaps[k][0]), snaps[k][1]
        base["simulations"] += 1
        res = runner.run(prof, z.STRATEGY_RETURN, ip * PREVIEW_STEP, stop_at_lift=True,
                         record=False, start=(k, v2))
        cache[ip] = bool(res.t_lift < 0)
        return cache[ip]

    coarse = int(round(SCAN_COARSE / PREVIEW_STEP))
    top = int(round(SCAN_TOP / PREVIEW_STEP))
    top_max = int(round(PREVIEW_MAX / PREVIEW_STEP))
    while not prevented(top):
        top += coarse
        if top > top_max:
            return dict(base, status="not-preventable", min_preview=-1.0)
    ip = top
    while ip - coarse >= 0 and prevented(ip - coarse):
        ip -= coarse
    while ip - 1 >= 0 and prevented(ip - 1):
        ip -= 1
    base["passes_at_zero"] = ip == 0 or prevented(0)
    return dict(base, status="found", min_preview=ip * PREVIEW_STEP)

