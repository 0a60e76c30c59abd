"""zmp-plot: a run as a PNG like the paper's Fig. 6 (steering, yZMP now and
previewed against the lift thresholds, zmpd's state, the roll state).

It reads whichever it is given and tells them apart by their content:
  - a CAN log of the bus (candump -L .log, or .asc/.blf/... by extension),
    decoded with cantools from zmp.dbc: the vehicle's STEERING, IMU and
    IMU_ATTITUDE frames and zmpd's ZMP_STATUS and ZMP_CORRECTION;
  - a `zmp sim` CSV (t_s, steer_rad, yzmp_now, yzmp_preview, guard state;
    with --strategy brake also speed_mps, brake_force_n);
  - a `zmp-plant` CSV (the closed loop, with the plant's own yZMP and roll).
Each panel is drawn from what the input has; a panel with nothing to show is
left out.  A run that brakes (zmp sim --strategy brake, the plant as brake
ECU, ZMP_BRAKE_REQUEST on the bus) gets a braking panel: the brake force
and the speed it costs.  Give a second run to overlay it (e.g. the
uncorrected one)."""
from __future__ import annotations

import argparse
import csv
import math
import sys
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

from . import cli

ZMPD_STATES = ("OK", "WARNING", "INTERVENING", "DEGRADED")
# zmp_guard_state by code, as zmp sim prints them; the first four are
# always drawn, the others when a run reaches them
GUARD_STATES = ("DRIVER", "RETURNING", "COUNTERING", "HOLD", "MPC", "BRAKING", "BRAKE_RELEASE")
# the brake force of a run: zmp sim's request in effect, the plant's applied
# force and zmpd's request (plant CSV, bus log)
BRAKE_SERIES = ("brake_force_n", "brake_applied_n", "brake_request_n")
DEG = 180.0 / math.pi


@dataclass
class Run:
    """Named series, each with its own time base: a bus log's messages come
    at different rates.  kind: log, sim or plant."""
    kind: str
    series: dict[str, tuple[list[float], list[Any]]] = field(default_factory=dict)  # name -> (times, values)
    state_names: tuple[str, ...] = ZMPD_STATES
    horizon: float | None = None

    def has(self, name: str) -> bool:
        return name in self.series and len(self.series[name][0]) > 0

    def t_range(self) -> tuple[float, float]:
        ts = [t for t, _ in self.series.values() if t]
        return min(t[0] for t in ts), max(t[-1] for t in ts)


def sniff(path: str) -> str:
    """log, sim or plant, from the first line of the file."""
    with open(path, "rb") as f:
        head = f.read(4096)
    if not head.strip():
        raise ValueError(f"{path}: empty")
    first = head.lstrip().split(b"\n", 1)[0].decode("utf-8", "replace").strip()
    if first.startswith("(") and "#" in first:
        return "log"
    cols = [c.strip() for c in first.split(",")]
    if "t_s" in cols and "yzmp_plant" in cols:
        return "plant"
    if "t_s" in cols and ("yzmp_now" in cols or "steer_rad" in cols):
        return "sim"
    if not path.lower().endswith((".csv", ".txt", ".log")):
        return "log"     # .asc, .blf, ...: python-can reads it by extension
    raise ValueError(f"{path}: not a candump -L log, a zmp sim CSV or a zmp-plant CSV "
                     f"(first line: {first[:60]!r})")


def read_csv(path: str, kind: str) -> Run:
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise ValueError(f"{path}: no rows")
    run = Run(kind, state_names=ZMPD_STATES if kind == "plant" else GUARD_STATES)
    try:
        t = [float(r["t_s"]) for r in rows]
    except (KeyError, ValueError) as e:
        raise ValueError(f"{path}: bad t_s column: {e}") from None
    for k in rows[0]:
        if k == "t_s" or k is None:
            continue
        vals = [r[k] for r in rows]
        if k == "state" and not _numeric(vals):
            idx = {n: i for i, n in enumerate(run.state_names)}
            vals = [idx.get(v, math.nan) for v in vals]
        try:
            run.series[k] = (t, [float(v) for v in vals])
        except (TypeError, ValueError):
            continue     # a text column we do not plot
    if run.has("horizon_s"):
        run.horizon = run.series["horizon_s"][1][0]
    return run


def _numeric(vals: Sequence[str]) -> bool:
    try:
        float(vals[0])
        return True
    except ValueError:
        return False


# (message, signal) -> series name; what a bus log can give each panel.
LOG_SIGNALS = {("STEERING", "RoadWheelAngle"): "steer_rad",
               ("ZMP_CORRECTION", "SteerRequest"): "corr_request_rad",
               ("ZMP_CORRECTION", "Active"): "corr_active",
               ("ZMP_STATUS", "YzmpNow"): "yzmp_now",
               ("ZMP_STATUS", "YzmpPreview"): "yzmp_preview",
               ("ZMP_STATUS", "State"): "state",
               ("ZMP_STATUS", "PreviewHorizon"): "horizon_s",
               ("IMU_ATTITUDE", "RollAngle"): "phi",
               ("IMU", "RollRate"): "phidot",
               ("IMU", "LatAccel"): "lat_accel",
               ("VEHICLE_SPEED", "Speed"): "V_x",
               ("ZMP_BRAKE_REQUEST", "BrakeForce"): "brake_request_n"}


def read_log(path: str) -> Run:
    """Decode every frame zmp.dbc knows, Crc checked; others are skipped."""
    import can
    from .dbc import Codec, crc_ok

    codec = Codec()
    run = Run("log")
    t0 = None
    bad = 0
    for m in can.LogReader(path):
        if m.is_error_frame or m.is_remote_frame:
            continue
        if t0 is None:
            t0 = m.timestamp
        data = bytes(m.data)
        try:
            name, sig = codec.decode(m.arbitration_id, data)
        except Exception:   # an id zmp.dbc does not have, or a frame it cannot hold
            continue
        if not crc_ok(m.arbitration_id, data):
            bad += 1
            continue
        for s, v in sig.items():
            key = LOG_SIGNALS.get((name, s))
            if key is not None:
                ts, vs = run.series.setdefault(key, ([], []))
                ts.append(m.timestamp - t0)
                vs.append(float(v))
    if t0 is None or not run.series:
        raise ValueError(f"{path}: no zmp.dbc frames in it")
    if bad:
        print(f"zmp-plot: {path}: {bad} frames with a bad Crc left out", file=sys.stderr)
    if run.has("horizon_s"):
        run.horizon = run.series["horizon_s"][1][-1]
    return run


def read_run(path: str) -> Run:
    kind = sniff(path)
    return read_log(path) if kind == "log" else read_csv(path, kind)


def _first(run: Run, name: str, pred: Callable[[Any], bool]) -> float | None:
    if not run.has(name):
        return None
    found: float | None = next((t for t, v in zip(*run.series[name]) if pred(v)), None)
    return found


def trigger_time(run: Run) -> float | None:
    """zmpd's INTERVENING (bus, plant) or the guard leaving DRIVER (sim)."""
    return _first(run, "state", lambda s: s == 2 if run.kind != "sim" else s >= 1)


def correction_span(run: Run) -> tuple[float, float] | None:
    for name in ("corr_applied", "corr_active"):
        if run.has(name):
            on = [t for t, a in zip(*run.series[name]) if a]
            if on:
                return on[0], on[-1]
    return None


def panels_for(runs: list[tuple[str, Run]]) -> list[str]:
    """The panels some run has data for, in the figure's order."""
    def have(*names: str) -> bool:
        return any(r.has(n) for _, r in runs for n in names)
    out = []
    if have("steer_rad", "driver_rad", "corr_request_rad"):
        out.append("steer")
    if have("yzmp_plant", "yzmp_now", "yzmp_preview"):
        out.append("yzmp")
    if have("state"):
        out.append("state")
    if any(brakes(r) for _, r in runs):
        out.append("brake")
    if have("phi", "phidot"):
        out.append("roll")
    return out


def speed_of(run: Run) -> str | None:
    """The series with the vehicle's speed: a CSV's speed_mps, the bus's
    VEHICLE_SPEED."""
    return next((n for n in ("speed_mps", "V_x") if run.has(n)), None)


def brakes(run: Run) -> bool:
    """A run that brakes: zmp sim's brake columns (--strategy brake), or a
    plant's or the bus's brake force that is not zero throughout."""
    if run.kind == "sim" and run.has("brake_force_n"):
        return True
    return any(run.has(n) and any(v for v in run.series[n][1]) for n in BRAKE_SERIES[1:])


def brake_panel(a: Any, runs: list[tuple[str, Run]], colors: Sequence[str]) -> None:
    """The brake force (kN, left axis) and the speed (m/s, right axis) of
    every run: the intervention and what it costs."""
    sp = a.twinx()
    for i, (label, r) in enumerate(runs):
        c = colors[i % len(colors)]
        for n, ls, what in (("brake_force_n", "-", "brake force"),
                            ("brake_applied_n", "-", "brake force applied"),
                            ("brake_request_n", ":", "zmpd's brake request")):
            if r.has(n) and (n == "brake_force_n" or any(r.series[n][1])):
                t, v = r.series[n]
                a.plot(t, [x / 1000.0 for x in v], color=c, ls=ls, lw=1.4 if ls == "-" else 1.0,
                       label=f"{what}, {label}")
        speed = speed_of(r)
        if speed is not None:
            t, v = r.series[speed]
            sp.plot(t, v, color=c, ls="--", lw=1.0,
                    label=f"speed, {label} (lost {v[0] - v[-1]:.2f} m/s)")
    a.set_ylabel("brake force (kN)")
    a.set_ylim(bottom=0.0)
    sp.set_ylabel("speed (m/s)")
    lines = a.get_legend_handles_labels()
    more = sp.get_legend_handles_labels()
    a.legend(lines[0] + more[0], lines[1] + more[1], loc="best", fontsize=8)


def plot(runs: list[tuple[str, Run]], out: str, title: str = "") -> list[str]:
    """Draw the panels the runs have; returns their names."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = panels_for(runs)
    if not names:
        raise ValueError("nothing to plot: no steering, yZMP, state or roll in the input")
    ratios = {"steer": 2, "yzmp": 3, "state": 1, "brake": 2, "roll": 2}
    fig, axes = plt.subplots(len(names), 1, figsize=(9, 2.5 * len(names) + 0.5), sharex=True,
                             gridspec_kw={"height_ratios": [ratios[n] for n in names]},
                             squeeze=False)
    ax = dict(zip(names, axes[:, 0]))
    main_label, main = runs[0]
    colors = ["C0", "C3", "C2"]

    def line(a: Any, run: Run, name: str, scale: float = 1.0, **kw: Any) -> None:
        if run.has(name):
            t, v = run.series[name]
            a.plot(t, [x * scale for x in v], **kw)

    if "steer" in ax:
        a = ax["steer"]
        for i, (label, r) in enumerate(runs):
            line(a, r, "steer_rad", DEG, color=colors[i % 3], label=f"road-wheel angle, {label}",
                 zorder=3 if i == 0 else 2)
        line(a, main, "driver_rad", DEG, color="k", ls=":", lw=1, label="driver's input (Eq. 26)")
        if main.has("corr_request_rad") and main.has("corr_active"):
            on = dict(zip(*main.series["corr_active"]))
            t, v = main.series["corr_request_rad"]
            pts = [(tt, vv * DEG) for tt, vv in zip(t, v) if on.get(tt, 1)]
            if pts:
                a.plot(*zip(*pts), ".", color="C1", ms=2, label="zmpd's SteerRequest")
        a.set_ylabel("steering (deg)")
        a.legend(loc="best", fontsize=8)

    if "yzmp" in ax:
        a = ax["yzmp"]
        for i, (label, r) in enumerate(runs):
            line(a, r, "yzmp_plant", color=colors[i % 3], lw=1.8, label=f"yZMP of the plant, {label}")
        # the plant's yZMP sets the scale when there is one, else zmpd's
        lo, hi = -1.3, 1.3
        for _, r in runs:
            for n in ("yzmp_plant",) if any(q.has("yzmp_plant") for _, q in runs) else ("yzmp_now", "yzmp_preview"):
                if r.has(n):
                    lo, hi = min(lo, min(r.series[n][1]) * 1.1), max(hi, max(r.series[n][1]) * 1.1)
        who = "zmpd" if main.kind != "sim" else "the library"
        horizon = f" (T = {main.horizon:.2f} s)" if main.horizon is not None else ""
        line(a, main, "yzmp_preview", color="C1", ls="--", lw=1.2, label=f"previewed yZMP from {who}{horizon}")
        line(a, main, "yzmp_now", color="C7" if main.has("yzmp_plant") else "C0", lw=0.9 if main.has("yzmp_plant") else 1.6,
             label=f"current yZMP from {who}")
        for i, (label, r) in enumerate(runs[1:], 1):   # a second zmp sim run: its own yZMP
            if not r.has("yzmp_plant"):
                line(a, r, "yzmp_now", color=colors[i % 3], lw=1.0, label=f"current yZMP, {label}")
        for y in (1.0, -1.0):
            a.axhline(y, color="k", lw=1, ls="-.")
        a.text(main.t_range()[1], 1.02, "wheel lift", ha="right", va="bottom", fontsize=8)
        a.set_ylabel("normalised yZMP")
        a.set_ylim(lo, hi)
        a.legend(loc="best", fontsize=8)

    if "state" in ax:
        a = ax["state"]
        t, s = main.series["state"] if main.has("state") else ([], [])
        a.step(t, s, "C4", where="post")
        shown = main.state_names
        if main.state_names is GUARD_STATES:   # the strategies' own states when reached
            top = max((int(v) for v in s if v == v), default=0)
            shown = GUARD_STATES[:max(4, top + 1)]
        a.set_yticks(range(len(shown)), shown, fontsize=8)
        a.set_ylim(-0.4, len(shown) - 0.6)
        a.set_ylabel("zmpd" if main.kind != "sim" else "guard")

    if "brake" in ax:
        brake_panel(ax["brake"], runs, colors)

    if "roll" in ax:
        a = ax["roll"]
        angle = any(r.has("phi") for _, r in runs)
        for i, (label, r) in enumerate(runs):
            line(a, r, "phi" if angle else "phidot", DEG, color=colors[i % 3], label=label)
        a.set_ylabel("roll angle (deg)" if angle else "roll rate (deg/s)")
        a.legend(loc="best", fontsize=8)

    span = correction_span(main)
    first = ax[names[0]]
    if span:
        first.axvspan(span[0], span[1], color="C0", alpha=0.08, lw=0)
        first.text(span[0], first.get_ylim()[0], " correction", fontsize=8, va="bottom", color="C0")
    trig = trigger_time(main)
    if trig is not None:
        for a in ax.values():
            a.axvline(trig, color="C4", lw=0.8, ls="--")
        if "state" in ax:
            ax["state"].annotate(f"trigger t* = {trig:.2f} s", (trig, 2), xytext=(8, -14),
                                 textcoords="offset points", fontsize=8, color="C4")
    lo, hi = main.t_range()
    axes[-1, 0].set_xlim(lo, hi)
    axes[-1, 0].set_xlabel("time (s)")
    for a in ax.values():
        a.grid(True, alpha=0.3)
    default_title = {"log": "zmpd on the bus (decoded from zmp.dbc)", "sim": "zmp sim",
                     "plant": "zmpd in closed loop over SocketCAN"}[main.kind]
    fig.suptitle(title or default_title, fontsize=11)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return names


def main(argv: Sequence[str] | None = None) -> int:
    return cli.guard("zmp-plot", _main, argv)


def _main(argv: Sequence[str] | None) -> int:
    ap = cli.Parser(prog="zmp-plot", description=__doc__.splitlines()[0],
                    epilog=__doc__.split("\n\n", 1)[1],
                    formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", type=cli.input_path,
                    help="candump -L log (or .asc/.blf), zmp sim CSV or zmp-plant CSV")
    ap.add_argument("baseline", nargs="?", type=cli.input_path,
                    help="optional second run to overlay (e.g. --no-correction)")
    ap.add_argument("-o", "--output", default="fig6.png", type=cli.output_path,
                    help="PNG to write (default fig6.png)")
    ap.add_argument("--labels", default="with zmpd,without correction",
                    help="comma-separated labels of the runs")
    ap.add_argument("--title", default="")
    a = ap.parse_args(argv)
    labels = a.labels.split(",")

    def read(path: str) -> Run:
        try:
            return read_run(path)
        except UnicodeDecodeError:
            raise cli.InputError(f"{path}: not text, not a candump log or a zmp CSV") from None
        except (ValueError, csv.Error) as e:
            raise cli.InputError(str(e) if str(e).startswith(path) else f"{path}: {e}") from None

    try:
        runs = [(labels[0], read(a.run))]
        if a.baseline:
            runs.append((labels[1] if len(labels) > 1 else "baseline", read(a.baseline)))
        drawn = plot(runs, a.output, a.title)
    except (OSError, ValueError) as e:
        print(f"zmp-plot: {e}", file=sys.stderr)
        return cli.USAGE_ERROR
    kinds = " + ".join(r.kind for _, r in runs)
    print(f"zmp-plot: wrote {a.output} ({kinds}: {', '.join(drawn)})", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
