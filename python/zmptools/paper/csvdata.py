"""The zmp CLI's CSV output read back: columns, the columns each command
must give, the amplitude x frequency Grid, and look-ups in them."""
from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass

import numpy as np

# A CLI CSV's columns by name: float arrays, or object arrays of strings.
Cols = dict[str, np.ndarray]


def read_csv(text: str) -> dict[str, np.ndarray]:
    """Columns of a CLI CSV: floats where every cell parses (empty -> NaN),
    strings otherwise.  Lines starting with '#' are comments."""
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.startswith("#")]
    if not lines:
        raise ValueError("empty CSV")
    rows = list(csv.reader(io.StringIO("\n".join(lines))))
    header = [h.strip() for h in rows[0]]
    body = rows[1:]
    for i, r in enumerate(body, start=2):
        if len(r) != len(header):
            raise ValueError(f"CSV line {i}: {len(r)} fields, header has {len(header)}")
    cols: dict[str, np.ndarray] = {}
    for j, name in enumerate(header):
        raw = [r[j].strip() for r in body]
        try:
            cols[name] = np.array([float(x) if x != "" else math.nan for x in raw], dtype=float)
        except ValueError:
            cols[name] = np.array(raw, dtype=object)
    return cols


def require(cols: Cols, names: str, what: str) -> None:
    missing = [n for n in names.split(",") if n not in cols]
    if missing:
        raise ValueError(f"{what}: missing columns {missing}")


SWEEP_COLS = ("maneuver,speed_mps,bank_deg,amplitude_deg,frequency_hz,min_preview_s,"
              "status,peak_uncorrected,peak_at_min_preview")
PEAKS_COLS = "preview_s,peak_now"
SIM_COLS = "t_s,steer_rad,yzmp_now,yzmp_preview,state"
BODE_COLS = "freq_hz,mag_now,phase_now_deg,mag_preview,phase_preview_deg"


@dataclass
class Grid:
    """A sweep over amplitude x frequency at one speed and bank.
    Arrays are [amplitude, frequency]; amplitudes ascending (most negative first)."""
    amplitudes: np.ndarray
    frequencies: np.ndarray
    preview: np.ndarray       # min preview, NaN unless found
    status: np.ndarray        # 'found', 'no_rollover', 'not_preventable', '' if absent
    peak_uncorrected: np.ndarray
    peak_at_min: np.ndarray

    @classmethod
    def from_sweep(cls, cols: Cols) -> "Grid":
        require(cols, SWEEP_COLS, "sweep")
        amps = np.unique(np.round(cols["amplitude_deg"], 6))
        freqs = np.unique(np.round(cols["frequency_hz"], 6))
        shape = (amps.size, freqs.size)
        g = cls(amps, freqs, np.full(shape, math.nan), np.full(shape, "", dtype=object),
                np.full(shape, math.nan), np.full(shape, math.nan))
        ia = np.searchsorted(amps, np.round(cols["amplitude_deg"], 6))
        jf = np.searchsorted(freqs, np.round(cols["frequency_hz"], 6))
        for k in range(ia.size):
            i, j = ia[k], jf[k]
            st = str(cols["status"][k])
            g.status[i, j] = st
            g.peak_uncorrected[i, j] = cols["peak_uncorrected"][k]
            if st == "found":
                g.preview[i, j] = cols["min_preview_s"][k]
                g.peak_at_min[i, j] = cols["peak_at_min_preview"][k]
        return g

    def mask(self, status: str) -> np.ndarray:
        return np.asarray(self.status == status)

    def count(self, status: str) -> int:
        return int(np.count_nonzero(self.mask(status)))

    @property
    def cells(self) -> int:
        return int(np.count_nonzero(self.status != ""))

    def at(self, amplitude: float, frequency: float) -> tuple[float, str]:
        i = np.flatnonzero(np.isclose(self.amplitudes, amplitude, atol=1e-6))
        j = np.flatnonzero(np.isclose(self.frequencies, frequency, atol=1e-6))
        if i.size == 0 or j.size == 0:
            return math.nan, ""
        return float(self.preview[i[0], j[0]]), str(self.status[i[0], j[0]])


def speed_grid(cols: Cols) -> Grid:
    """A sweep over amplitude x speed (one frequency) as a Grid whose second
    axis holds the speeds."""
    require(cols, SWEEP_COLS, "sweep")
    return Grid.from_sweep(dict(cols, frequency_hz=cols["speed_mps"]))


def point_preview(cols: Cols, amplitude: float, frequency: float) -> tuple[float, str]:
    k = np.flatnonzero(np.isclose(cols["amplitude_deg"], amplitude)
                       & np.isclose(cols["frequency_hz"], frequency))
    if k.size == 0:
        return math.nan, ""
    return float(cols["min_preview_s"][k[0]]), str(cols["status"][k[0]])


def driver_side(uncorrected: Cols) -> int:
    """+1 or -1: the sign of yZMP where the driver's input alone lifts the wheels."""
    y = uncorrected["yzmp_now"]
    return 1 if np.nanmax(y) >= -np.nanmin(y) else -1
