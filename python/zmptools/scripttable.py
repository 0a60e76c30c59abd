"""The per-script tables of docs/scenarios.md: the closed-loop one from the
records the e2e script runs leave (build/.../e2e-metrics.jsonl, `make
scenarios-table`), and the minimum preview of every shipped script at its
speed profile and at its first speed held (`make scenarios-preview`)."""
from __future__ import annotations

import csv
import io
import json
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Iterable, Sequence


def fmt(v: float | None, spec: str = ".2f", none: str = "-") -> str:
    if v is None or v != v:
        return none
    return format(v, spec)


def when(t: float | None) -> str:
    return "none" if t is None or t != t or t < 0 else f"{t:.2f} s"


def table(lines: Iterable[str]) -> str:
    rows = [json.loads(x) for x in lines if x.strip()]
    rows = [r for r in rows if r["test"].startswith("script_")]
    out = ["| script | trigger (zmpd / library) | peak \\|yZMP\\| with zmpd | library | "
           "without | peak path error with zmpd | without |",
           "|---|---|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: r["test"]):
        drv = r.get("driver")
        out.append("| %s | %s / %s | %.3f | %.3f | %.3f | %s | %s |" % (
            r["test"][len("script_"):], when(r["trigger_s"]), when(r["lib_trigger_s"]),
            r["peak_zmpd"], r["peak_lib"], r["peak_without"],
            fmt(r["path_error_zmpd"]) + " m" if drv else "-",
            fmt(r["path_error_without"]) + " m" if drv else "-"))
    return "\n".join(out) + "\n"


def min_preview(cli: str, vehicle: str, series: str, args: list[str]) -> dict[str, str]:
    """`zmp sim --input SERIES --format min-preview`'s one row."""
    r = subprocess.run([cli, "sim", "--vehicle", vehicle, "--input", series, *args,
                        "--format", "min-preview"], capture_output=True, text=True, check=True)
    return next(csv.DictReader(io.StringIO(r.stdout)))


def preview_row(cli: str, vehicle: str, path: Path, tmp: Path) -> str:
    from . import script as S   # numpy and the driver model: only for this table
    s = S.load(path)
    rows = S.compile_series(s)
    held = [(t, d, rows[0][2], b) for t, d, _, b in rows]
    # the series' preview search asks the open-loop corrections and the
    # brake; the MPC's question is its horizon (zmp sweep --strategy)
    mpc = s.guard.strategy in S.PLANNING
    args = S.Guard().sim_args() if mpc else s.guard.sim_args()   # mpc: for the peak without
    res = []
    for name, series in (("profile", rows), ("held", held)):
        f = tmp / f"{path.stem}-{name}.csv"
        with open(f, "w") as out:
            S.write_csv(series, out)
        res.append(min_preview(cli, vehicle, str(f), args))
    speeds = [r[2] for r in rows]

    def cell(r: dict[str, str]) -> str:
        if mpc:
            return f"{s.guard.strategy}: a horizon (zmp sweep)"
        if r["status"] != "found":
            return r["status"].replace("_", " ")
        return f"{float(r['min_preview_s']):.2f} s ({float(r['peak_at_min_preview']):.3f})"

    return "| %s | %.1f → %.1f | %.3f | %s | %.3f | %s |" % (
        path.stem, speeds[0], speeds[-1], float(res[0]["peak_uncorrected"]), cell(res[0]),
        float(res[1]["peak_uncorrected"]), cell(res[1]))


def previews(cli: str, vehicle: str, scripts: list[Path]) -> str:
    out = ["| script | speed, m/s | peak without | minimum preview (peak) | "
           "first speed held: peak without | minimum preview (peak) |",
           "|---|---|---|---|---|---|"]
    with tempfile.TemporaryDirectory() as d:
        for p in sorted(scripts):
            out.append(preview_row(cli, vehicle, p, Path(d)))
    return "\n".join(out) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["previews"] and len(argv) >= 4:
        try:
            sys.stdout.write(previews(argv[1], argv[2], [Path(p) for p in argv[3:]]))
        except (OSError, subprocess.CalledProcessError) as e:
            err = getattr(e, "stderr", "") or e
            print(f"zmptools.scripttable: {str(err).strip()}", file=sys.stderr)
            return 2
        return 0
    if len(argv) != 1:
        print("usage: python -m zmptools.scripttable E2E-METRICS.jsonl\n"
              "       python -m zmptools.scripttable previews ZMP-CLI VEHICLE SCRIPT.toml...",
              file=sys.stderr)
        return 2
    try:
        with open(argv[0]) as f:
            sys.stdout.write(table(f))
    except (OSError, ValueError, KeyError) as e:
        print(f"zmptools.scripttable: {argv[0]}: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
