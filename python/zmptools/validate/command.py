"""The command line of zmp-validate: its options, and each subcommand's
run and output.  The multibody modules are imported only once the options
are read, so that --help works without the [validate] extra."""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from .. import cli
from .. import lib as z
from .. import paths
from .maneuver import DEFAULT_SET, Maneuver, up_slope
from .settings import SPEED, ZMPD_HORIZON, ZMPD_Y_MAX

DESCRIPTION = "zmp-validate: libzmp's linear roll model against CommonRoad's multibody model."


def default_vehicle() -> str:
    return paths.find_data("vehicles", "vw-vanagon.ini", "pass --vehicle")


def parse_list(s: str) -> list[float]:
    if ":" in s:
        a, b, n = s.split(":")
        return [float(x) for x in np.linspace(float(a), float(b), int(n))]
    return [float(x) for x in s.split(",")]



def list_arg(lo: float, hi: float, most: int = 200) -> Callable[[str], str]:
    """argparse type of a parse_list() value: every value finite in [lo, hi],
    at most `most` of them (a count is what linspace would allocate)."""
    def parse(s: str) -> str:
        parts = s.split(":")
        value = cli.number(lo, hi)
        if len(parts) == 3:
            cli.number(1, most, integer=True)(parts[2])
            value(parts[0])
            value(parts[1])
        elif len(parts) == 1:
            values = s.split(",")
            if len(values) > most:
                raise argparse.ArgumentTypeError(f"more than {most} values")
            for x in values:
                value(x)
        else:
            raise argparse.ArgumentTypeError(f"{s!r} is not a,b,c or start:stop:count")
        return s
    parse.__name__ = "list"
    return parse


def contour_grid_args(p: argparse.ArgumentParser) -> None:
    """--amplitudes and --frequencies, by default the validated contour grid's."""
    p.add_argument("--amplitudes", default="2:8:7", type=list_arg(-45.0, 45.0),
                   help="deg: a,b,c or start:stop:count (default: the contour's 2:8:7)")
    p.add_argument("--frequencies", default="0.2:1.6:8", type=list_arg(0.01, 10.0),
                   help="Hz (default: the contour's 0.2:1.6:8)")


def main(argv: Sequence[str] | None = None) -> int:
    return cli.guard("zmp-validate", _main, argv)


def _main(argv: Sequence[str] | None) -> int:
    ap = cli.Parser(
        prog="zmp-validate", description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n"
               "  zmp-validate table\n"
               "  zmp-validate table --format csv -o table.csv --no-preview\n"
               "  zmp-validate contour --amplitudes 2:8:4 --frequencies 0.3:1.5:4 --out build/paper/validate\n"
               "  zmp-validate trace --amplitude 3 --frequency 0.6 --preview 0.2 --out trace.png\n"
               "  zmp-validate --script scenarios/fishhook.toml\n")
    ap.add_argument("--vehicle", default=None, help="roll-model INI (default vehicles/vw-vanagon.ini)")
    ap.add_argument("--speed", type=cli.number(0.0, 80.0, lo_open=True), default=SPEED,
                    help="m/s, (0, 80] (default %(default)s)")
    ap.add_argument("--bank", type=cli.number(-28.0, 28.0), default=0.0,
                    help="deg (default 0); emulated in the multibody model by the road-plane "
                         "component of gravity.  With a bank, amplitudes steer up the slope "
                         "(their sign is made opposite to the bank's), as in the paper")
    ap.add_argument("--no-rate-limit", action="store_true",
                    help="let the multibody steering move faster than the set's 0.4 rad/s")
    ap.add_argument("--script", metavar="FILE.toml",
                    help="compare the two models on a manoeuvre script (docs/scenarios.md) "
                         "instead of a subcommand; the script's vehicle is replaced by --vehicle")
    ap.add_argument("--format", dest="script_format", choices=("text", "json"), default="text",
                    help="with --script: text table or JSON")
    sub = ap.add_subparsers(dest="cmd")
    t = sub.add_parser("table", help="lift times, yZMP at lift, minimum previews")
    t.add_argument("--format", choices=("text", "csv", "json"), default="text")
    t.add_argument("-o", "--output", default="-", type=cli.output_path)
    t.add_argument("--csv", default=None, type=cli.output_path,
                   help="also write the rows as CSV to this file")
    t.add_argument("--no-preview", action="store_true", help="skip the minimum-preview searches")
    c = sub.add_parser("contour", help="minimum preview over amplitude x frequency, both models")
    c.add_argument("--amplitudes", default="2:8:4", type=list_arg(-45.0, 45.0),
                   help="deg: a,b,c or start:stop:count (at most 200)")
    c.add_argument("--frequencies", default="0.3:1.5:5", type=list_arg(0.01, 10.0),
                   help="Hz: a,b,c or start:stop:count (at most 200)")
    c.add_argument("--out", required=True, help="directory for contour.png and contour.csv")
    q = sub.add_parser("mpc", help="the MPC strategy on both models: lift, margin, y_max")
    q.add_argument("--horizon", type=float, default=0.34, help="s (default 0.34)")
    q.add_argument("-o", "--output", default="-")
    bs = sub.add_parser("brake+steer", help="the MPC with the brake force as a second "
                                           "decision variable on both models: lift, margin, "
                                           "y_max, speed lost")
    bs.add_argument("--horizon", type=cli.number(0.02, 0.8), default=0.34, help="s (default 0.34)")
    bs.add_argument("--rho-brake", type=cli.number(0.0, 1e6, lo_open=True, hi_open=True), default=None,
                    help="weight of (kN)^2 against (deg)^2 (default: the library's)")
    bs.add_argument("-o", "--output", default="-", type=cli.output_path)
    d = sub.add_parser("defaults", help="zmpd's shipped settings on the contour grid, "
                                        "multibody vehicle: lift per cell")
    contour_grid_args(d)
    d.add_argument("--horizon", type=cli.number(0.02, 0.8), default=ZMPD_HORIZON,
                   help="s (default 0.4, zmpd's)")
    d.add_argument("--y-max", type=cli.number(0.05, 2.0), default=ZMPD_Y_MAX,
                   help="MPC bound (default 0.9, zmpd's)")
    d.add_argument("--brake-steer", action="store_true",
                   help="also zmpd --strategy brake+steer (its [mpc] defaults)")
    d.add_argument("--csv", default=None, type=cli.output_path, help="also write the rows")
    b = sub.add_parser("brake", help="the brake strategy on both models over the contour grid: "
                                     "the linear preview for braking, lift on the multibody")
    contour_grid_args(b)
    b.add_argument("--csv", default=None, type=cli.output_path, help="also write the rows")
    r = sub.add_parser("trace", help="yZMP time traces of one evasive manoeuvre, both models")
    r.add_argument("--amplitude", type=cli.number(-45.0, 45.0), default=3.0, help="deg")
    r.add_argument("--frequency", type=cli.number(0.0, 10.0, lo_open=True), default=0.6,
                   help="Hz")
    r.add_argument("--preview", type=cli.number(0.0, 2.55), default=0.2, help="s")
    r.add_argument("--out", required=True, type=cli.output_path, help="PNG file")
    args = ap.parse_args(argv)
    try:   # the [validate] extra: commonroad-vehicle-models
        from .. import mb  # noqa: F401
    except ImportError as e:
        print(f"zmp-validate: {e}: the multibody model is an extra: "
              "pip install 'zmptools[validate]'", file=sys.stderr)
        return 2
    from .brake import brake_grid, print_brake
    from .contour import contour_grid, draw_contours, write_contour_csv
    from .defaults import defaults_grid, print_defaults
    from .linear import LinearSearch
    from .mpc import mpc_table
    from .multibody import MbRunner
    from .rows import write_csv
    from .script_compare import print_script_compare, script_compare
    from .table import compare, print_table
    from .trace import draw_trace

    try:
        v = z.load_vehicle(args.vehicle or default_vehicle())
    except (z.ZmpError, FileNotFoundError, paths.MissingPiece) as e:
        print(f"zmp-validate: {e}", file=sys.stderr)
        return 2
    if args.script:
        from ..script import ScriptError
        if args.cmd:
            ap.error("--script runs instead of a subcommand")
        try:
            compared = script_compare(v, args.script, not args.no_rate_limit)
        except ScriptError as e:
            print(f"zmp-validate: {e}", file=sys.stderr)
            return 2
        if args.script_format == "json":
            json.dump(compared, sys.stdout, indent=1)
            print()
        else:
            print_script_compare(compared)
        return 0
    if not args.cmd:
        ap.error("a subcommand (table, contour, defaults, mpc, brake, brake+steer, trace) or "
                 "--script FILE")
    runner = MbRunner(v, speed=args.speed, bank=math.radians(args.bank),
                      rate_limit=not args.no_rate_limit)

    if args.cmd == "table":
        t0 = time.perf_counter()
        ls = gs = None
        if not args.no_preview:
            ls = LinearSearch(v, runner.speed, runner.bank, runner.dt)
            gs = LinearSearch(v, runner.speed, runner.bank, runner.dt, kind=z.MODEL_ROLL_LAG)
        rows = [compare(v, runner, up_slope(m, runner.bank), with_preview=not args.no_preview,
                        lin_search=ls, lag_search=gs) for m in DEFAULT_SET]
        el = time.perf_counter() - t0
        f = sys.stdout if args.output == "-" else open(args.output, "w", newline="")
        if args.format == "text":
            print_table(rows, f)
            print("# %.1f s; lift: linear |yZMP| >= 1, multibody F_z < %.1f %% static; "
                  "clip = multibody steps at the steering-rate limit" %
                  (el, 100 * mb.LIFT_FRACTION), file=f)
        elif args.format == "csv":
            write_csv(rows, f)
        else:
            json.dump({"rows": rows, "seconds": el}, f, indent=1)
        if f is not sys.stdout:
            f.close()
        if args.csv:
            with open(args.csv, "w", newline="") as g:
                write_csv(rows, g)
        return 0

    if args.cmd == "contour":
        amps, freqs = parse_list(args.amplitudes), parse_list(args.frequencies)
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        print("zmp-validate: %d x %d cells" % (len(amps), len(freqs)), file=sys.stderr)
        lin, lag, mbg, status, el = contour_grid(v, runner, amps, freqs, log=sys.stderr)
        write_contour_csv(out / "contour.csv", amps, freqs, lin, lag, mbg, status)
        clip = np.array([[status[(a, fr)][3] > 0 for fr in freqs] for a in amps])
        draw_contours(np.array(amps), np.array(freqs), lin, mbg, out / "contour.png", clip=clip,
                      speed=args.speed, bank_deg=args.bank, lag=lag)
        print("zmp-validate: %s/contour.png, contour.csv (%.1f s, %.2f s per cell)" %
              (out, el, el / (len(amps) * len(freqs))), file=sys.stderr)
        return 0

    if args.cmd == "defaults":
        t0 = time.perf_counter()
        rows = defaults_grid(v, runner, parse_list(args.amplitudes),
                             parse_list(args.frequencies), args.horizon, args.y_max,
                             log=sys.stderr, brake_steer=args.brake_steer)
        print_defaults(rows, args.horizon, args.y_max, time.perf_counter() - t0)
        if args.csv:
            with open(args.csv, "w", newline="") as g:
                write_csv(rows, g)
        return 0 if not any(r["return_lift"] or r["mpc_lift"] or r.get("bs_lift")
                            for r in rows) else 1

    if args.cmd == "brake":
        t0 = time.perf_counter()
        rows = brake_grid(v, runner, parse_list(args.amplitudes), parse_list(args.frequencies),
                          log=sys.stderr)
        print_brake(rows, time.perf_counter() - t0)
        if args.csv:
            with open(args.csv, "w", newline="") as g:
                write_csv(rows, g)
        return 0

    if args.cmd in ("mpc", "brake+steer"):
        f = sys.stdout if args.output == "-" else open(args.output, "w")
        mpc_table(v, args, f, brake=args.cmd == "brake+steer")
        return 0

    m = up_slope(Maneuver("evasive", args.amplitude, args.frequency), runner.bank)
    draw_trace(v, runner, m, args.preview, args.out)
    return 0



if __name__ == "__main__":
    sys.exit(main())
