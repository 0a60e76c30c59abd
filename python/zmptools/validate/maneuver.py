"""The steering both models of zmp-validate get: a manoeuvre, its sign on a
bank, and the set the table and the MPC comparison run."""
from __future__ import annotations

import math
from dataclasses import dataclass

from .. import lib as z

KINDS = {"evasive": z.PROFILE_EVASIVE, "fishhook": z.PROFILE_FISHHOOK,
         "sine-dwell": z.PROFILE_SINE_DWELL}


@dataclass
class Maneuver:
    kind: str = "evasive"
    amplitude_deg: float = 3.0
    frequency: float = 0.6

    def profile(self, rate_limit: float) -> z.Profile:
        p = z.make_profile(KINDS[self.kind], math.radians(self.amplitude_deg), self.frequency)
        if self.kind == "fishhook":
            # NHTSA's 720 deg/s at the handwheel (0.74 rad/s at the road wheels
            # over 17:1) is above what the parameter set allows: ramp at the
            # set's limit in BOTH models so that they see the same steering.
            p.rate = rate_limit
        return p

    @property
    def label(self) -> str:
        if self.kind == "evasive":
            return f"evasive {self.amplitude_deg:g} deg {self.frequency:g} Hz"
        return f"{self.kind} {self.amplitude_deg:g} deg"



def up_slope_sign(bank: float) -> float:
    """Sign that makes an amplitude steer up the slope (the paper's case)."""
    return -1.0 if bank > 0.0 else 1.0


def up_slope(m: Maneuver, bank: float) -> Maneuver:
    if bank == 0.0:
        return m
    return Maneuver(m.kind, up_slope_sign(bank) * abs(m.amplitude_deg), m.frequency)



DEFAULT_SET = [
    Maneuver("evasive", 2.0, 0.6), Maneuver("evasive", 3.0, 0.3),
    Maneuver("evasive", 3.0, 1.2), Maneuver("evasive", 4.0, 0.6),
    Maneuver("evasive", 6.0, 1.0), Maneuver("fishhook", 3.0, 0.7),
    Maneuver("sine-dwell", 3.0, 0.7),
]

