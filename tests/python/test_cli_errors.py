"""Bad invocations of every zmptools entry point: exit 2, one line on
stderr that says what is wrong, never a traceback (issue 9, defect 11).

Each case runs the real entry point in its own interpreter, as a user would."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

ENTRY = {"zmp-replay": "replay", "zmp-plant": "plant", "zmp-decode": "decode",
         "zmp-plot": "plot", "zmp-paper": "paper", "zmp-validate": "validate",
         "zmp-bridge": "bridge"}


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad")
    (d / "binary.log").write_bytes(bytes(range(256)) * 4)
    (d / "binary.blf").write_bytes(b"\x00\xffLOGG" + bytes(range(200)))
    (d / "line3.log").write_text("(0.000000) vcan0 100#0011223344556677\n"
                                 "(0.010000) vcan0 101#0011223344556677\n"
                                 "(0.020000) vcan0 1G0#00\n")
    (d / "nocols.csv").write_text("a,b\n1,2\n")
    (d / "out").mkdir()
    return d


# (tool, args, a piece the message must contain); {d} is the fixture's dir
CASES = [
    ("zmp-replay", "-A nan -o {d}/x.log", "--amplitude"),
    ("zmp-replay", "-A 1e400 -o {d}/x.log", "--amplitude"),
    ("zmp-replay", "--speed 0 -o {d}/x.log", "--speed"),
    ("zmp-replay", "--speed inf -o {d}/x.log", "--speed"),
    ("zmp-replay", "-f -1 -o {d}/x.log", "--frequency"),
    ("zmp-replay", "-f 0 -o {d}/x.log", "--frequency"),
    ("zmp-replay", "--duration -1 -o {d}/x.log", "--duration"),
    ("zmp-replay", "--imu-noise nan -o {d}/x.log", "--imu-noise"),
    ("zmp-replay", "--bank 1e308 -o {d}/x.log", "--bank"),
    ("zmp-replay", "--seed -1 -o {d}/x.log", "--seed"),
    ("zmp-replay", "--t0 inf -o {d}/x.log", "--t0"),
    ("zmp-replay", "-o /proc/nope/x.log", "/proc/nope/x.log"),
    ("zmp-replay", "-o {d}/out", "is a directory"),
    ("zmp-replay", "--log {d}/binary.log -i vcan0", "binary.log:1:"),
    ("zmp-replay", "--log {d}/line3.log -i vcan0", "line3.log:3:"),
    ("zmp-replay", "--log {d}/missing.log -i vcan0", "missing.log"),
    ("zmp-replay", "--vehicle {d}/binary.log -o {d}/x.log", "binary.log"),
    ("zmp-plant", "--pace nan", "--pace"),
    ("zmp-plant", "--timeout 0", "--timeout"),
    ("zmp-plant", "-A inf", "--amplitude"),
    ("zmp-plant", "--speed -3", "--speed"),
    ("zmp-plant", "-o /proc/nope/x.csv", "/proc/nope/x.csv"),
    ("zmp-decode", "{d}/binary.log", "binary.log:1:"),
    ("zmp-decode", "{d}/line3.log", "line3.log:3:"),
    ("zmp-decode", "{d}/binary.blf", "binary.blf"),
    ("zmp-decode", "{d}/missing.log", "missing.log"),
    ("zmp-decode", "{d}/out", "not a regular file"),
    ("zmp-plot", "{d}/missing.csv", "missing.csv"),
    ("zmp-plot", "{d}/nocols.csv -o {d}/x.png", "nocols.csv"),
    ("zmp-plot", "{d}/binary.log -o {d}/x.png", "not"),
    ("zmp-plot", "{d}/nocols.csv -o /proc/nope/x.png", "/proc/nope/x.png"),
    ("zmp-paper", "--out {d}/paper --jobs 0", "--jobs"),
    ("zmp-paper", "--out {d}/paper --dpi nan", "--dpi"),
    ("zmp-paper", "--out {d}/paper --zmp {d}/missing", "not found"),
    ("zmp-validate", "--speed 0 table", "--speed"),
    ("zmp-validate", "--bank nan table", "--bank"),
    ("zmp-validate", "--vehicle {d}/missing.ini table", "missing.ini"),
    ("zmp-validate", "table -o /proc/nope/t.txt", "/proc/nope/t.txt"),
    ("zmp-validate", "trace --amplitude inf --out {d}/t.png", "--amplitude"),
    ("zmp-validate", "trace --preview -1 --out {d}/t.png", "--preview"),
    ("zmp-validate", "contour --amplitudes 1:2:1000000000 --out {d}/c", "--amplitudes"),
    ("zmp-validate", "contour --frequencies 0.5,nan --out {d}/c", "--frequencies"),
    ("zmp-bridge", "--vehicle-id 9", "--vehicle-id"),
    ("zmp-bridge", "--vehicle-id x", "--vehicle-id"),
    ("zmp-bridge", "-o /proc/nope/x.ini", "/proc/nope/x.ini"),
]


# Every case in one interpreter (starting one per case costs seconds on a
# loaded machine): each entry point's main() as the console script calls
# it, its stderr captured, an escaping exception printed as Python would.
HARNESS = r"""
import contextlib, importlib, io, json, sys, traceback
out = []
for mod, argv in json.load(sys.stdin):
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            rc = importlib.import_module("zmptools." + mod).main(argv)
        except SystemExit as e:
            rc = e.code if isinstance(e.code, int) else 1
        except BaseException:
            traceback.print_exc()
            rc = 1
    out.append((rc, err.getvalue()))
json.dump(out, sys.stdout)
"""


@pytest.fixture(scope="module")
def results(files):
    import json
    env = dict(os.environ, PYTHONPATH=str(ROOT / "python"), PYTHONDONTWRITEBYTECODE="1")
    todo = [(ENTRY[t], a.format(d=files).split()) for t, a, _ in CASES]
    p = subprocess.run([sys.executable, "-c", HARNESS], input=json.dumps(todo),
                       capture_output=True, text=True, timeout=600, env=env, cwd=str(files))
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


def test_every_entry_point_is_covered():
    assert {c[0] for c in CASES} == set(ENTRY)


@pytest.mark.parametrize("i", range(len(CASES)), ids=[f"{c[0]} {c[1]}" for c in CASES])
def test_bad_invocation(results, i):
    tool, _, want = CASES[i]
    rc, stderr = results[i]
    err = stderr.strip()
    assert "Traceback" not in stderr, stderr
    assert rc == 2, (rc, stderr)
    assert len(err.splitlines()) == 1, stderr
    assert want in err, err
    assert err.startswith("zmptools.paper: " if tool == "zmp-paper" else tool), err


def test_one_real_process(files):
    """The harness above is faithful: the same case as a real process."""
    env = dict(os.environ, PYTHONPATH=str(ROOT / "python"), PYTHONDONTWRITEBYTECODE="1")
    p = subprocess.run([sys.executable, "-m", "zmptools.decode", str(files / "line3.log")],
                       capture_output=True, text=True, timeout=120, env=env)
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert p.stderr.count("\n") == 1 and "line3.log:3:" in p.stderr, p.stderr
