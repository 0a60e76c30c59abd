"""Running the zmp CLI for make paper: each output kept under OUT/data/ (the
cache --cached reads back), with its wall time."""
from __future__ import annotations

import json
import re
import shlex
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable


class CliError(RuntimeError):
    pass


@dataclass
class Runner:
    """Runs `zmp` and keeps each output as OUT/data/NAME.csv, or (cached)
    reads those files back.  Wall times go to OUT/data/timings.json."""
    zmp: str
    data_dir: Path
    cached: bool = False
    jobs: int | None = None
    cwd: Path | None = None   # the source tree: vehicle paths are relative to it
    timings: dict[str, dict[str, Any]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.data_dir.mkdir(parents=True, exist_ok=True)
        tfile = self.data_dir / "timings.json"
        if self.cached and tfile.exists():
            self.timings = json.loads(tfile.read_text())

    def derived(self, name: str, make: Callable[[Runner], str]) -> str:
        """OUT/data/NAME.csv made by make(self) from several runs (or read back)."""
        path = self.data_dir / f"{name}.csv"
        if self.cached:
            return path.read_text()
        t0 = time.perf_counter()
        text = make(self)
        path.write_text(text)
        self.timings[name] = {"seconds": time.perf_counter() - t0, "command": f"(several runs: {name})"}
        (self.data_dir / "timings.json").write_text(json.dumps(self.timings, indent=1))
        return text

    def run(self, name: str, args: list[str], ext: str = "csv", keep: bool = True) -> str:
        path = self.data_dir / f"{name}.{ext}"
        if self.cached:
            return path.read_text()
        if args and args[0] == "sweep" and self.jobs:
            args = args + ["--jobs", str(self.jobs)]
        cmd = [self.zmp] + args
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True, cwd=self.cwd)
        wall = time.perf_counter() - t0
        if proc.returncode != 0:
            raise CliError(f"{shlex.join(cmd)} exited {proc.returncode}: {proc.stderr.strip()}")
        if not keep:
            return proc.stdout + proc.stderr
        path.write_text(proc.stdout)
        self.timings[name] = {"seconds": wall, "command": shlex.join(["build/bin/zmp"] + args)}
        m = re.search(r"(\d+) cells in ([0-9.]+) s on (\d+) thread", proc.stderr)
        if m:  # the CLI's own count of the search, without process start-up
            self.timings[name].update(cells=int(m.group(1)), search_s=float(m.group(2)),
                                      threads=int(m.group(3)))
        (self.data_dir / "timings.json").write_text(json.dumps(self.timings, indent=1))
        print(f"  {name:<14} {wall:6.2f} s  {shlex.join(args)}", file=sys.stderr)
        return proc.stdout
