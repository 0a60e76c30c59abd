"""The linear model's side of zmp-validate: libzmp's runs and its
minimum-preview search, on this package's lattice."""
from __future__ import annotations

from typing import Any

import numpy as np

from .. import lib as z
from .settings import ACCEPT, BANK, DT, PREVIEW_MAX, PREVIEW_STEP, SPEED


def LinearSearch(v: z.Vehicle, speed: float = SPEED, bank: float = BANK, dt: float = DT,
                 kind: int = z.MODEL_ROLL) -> z.Search:
    """The linear model's minimum preview per cell, on this module's lattice."""
    return z.Search(v, speed, bank, dt, kind, accept=ACCEPT, preview_step=PREVIEW_STEP,
                    preview_max=PREVIEW_MAX)


def linear_run(v: z.Vehicle, prof: z.Profile, strategy: int = z.STRATEGY_NONE,
               preview: float = 0.0, speed: float = SPEED, bank: float = BANK, dt: float = DT,
               duration: float = 0.0) -> dict[str, Any]:
    cfg = z.sim_config(speed=speed, bank=bank, dt=dt, profile=prof, strategy=strategy,
                       preview=preview, duration=duration)
    samples, summ = z.simulate(v, cfg)
    return {"t": np.array([s["t"] for s in samples]),
            "steer": np.array([s["steer"] for s in samples]),
            "yzmp": np.array([s["yzmp_now"] for s in samples]),
            "yzmp_preview": np.array([s["yzmp_preview"] for s in samples]),
            "t_lift": summ.t_lift, "peak": summ.peak_now, "t_trigger": summ.t_trigger}

