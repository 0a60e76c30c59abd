"""What every zmptools entry point shares on its command line.

Bad input gets one line on stderr and exit status 2, never a traceback:
argparse types that refuse a number that is not finite or not in range,
naming the option; a parser whose errors are that one line; an output path
checked before any work is done; a log reader that names the file and the
line of a bad record; and guard(), the top of every main(), which turns an
I/O or decode error that still gets through into the same one line.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any, Callable, Iterator, NoReturn

if TYPE_CHECKING:
    import can

USAGE_ERROR = 2


class InputError(Exception):
    """A bad file or value, said in one line ("file:line: what")."""


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors ("prog: argument --x: ...") and exit 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(USAGE_ERROR, f"{self.prog}: {message} (try --help)\n")


def _fmt(x: float) -> str:
    return f"{x:g}"


def number(lo: float | None = None, hi: float | None = None, *, lo_open: bool = False,
           hi_open: bool = False, integer: bool = False) -> Callable[[str], float]:
    """An argparse type: a finite number (an integer if asked) in the range
    lo..hi, either end open or absent.  The message gives the range."""
    lb = "(" if lo_open else "["
    rb = ")" if hi_open else "]"
    span = f"{lb}{'-inf' if lo is None else _fmt(lo)}, {'inf' if hi is None else _fmt(hi)}{rb}"
    what = "an integer" if integer else "a finite number"

    def parse(s: str) -> float:
        x: float
        try:
            x = int(s, 10) if integer else float(s)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{s!r} is not {what}") from None
        if not integer and not math.isfinite(x):
            raise argparse.ArgumentTypeError(f"{s!r} is not {what}")
        if ((lo is not None and (x <= lo if lo_open else x < lo)) or
                (hi is not None and (x >= hi if hi_open else x > hi))):
            raise argparse.ArgumentTypeError(f"{s} outside {span}")
        return x

    parse.__name__ = "integer" if integer else "number"
    return parse


def finite(s: str) -> float:
    return number()(s)


finite.__name__ = "number"


def output_path(s: str) -> str:
    """An argparse type for a file to write: '-' or a path whose directory
    exists and is writable, so a typo fails before the work, not after."""
    if s == "-":
        return s
    p = Path(s)
    d = p.parent if str(p.parent) else Path(".")
    if p.is_dir():
        raise argparse.ArgumentTypeError(f"{s}: is a directory")
    if not d.is_dir():
        raise argparse.ArgumentTypeError(f"{s}: no such directory {str(d)!r}")
    if not os.access(d, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"{s}: directory {str(d)!r} is not writable")
    return s


def input_path(s: str) -> str:
    """An argparse type for a file to read: an existing regular file."""
    p = Path(s)
    if not p.exists():
        raise argparse.ArgumentTypeError(f"{s}: no such file")
    if not p.is_file():
        raise argparse.ArgumentTypeError(f"{s}: not a regular file")
    return s


class _CountingLines:
    """A text file whose lines are counted as a reader takes them."""

    def __init__(self, f: IO[str]):
        self.f = f
        self.line = 0

    def __iter__(self) -> Iterator[str]:
        for text in self.f:
            self.line += 1
            yield text

    def __getattr__(self, name: str) -> Any:
        return getattr(self.f, name)


def read_log(path: str) -> Iterator[can.Message]:
    """The messages of a CAN log (format by extension, python-can's readers);
    a bad record raises InputError naming the file, and for a candump -L
    .log the line."""
    import can
    if path.lower().endswith(".log"):
        try:
            f = open(path, encoding="ascii", newline=None)
        except OSError as e:
            raise InputError(f"{path}: {e.strerror or e}") from None
        lines = _CountingLines(f)
        try:
            reader = can.CanutilsLogReader(lines)
            reader.file = lines  # type: ignore[assignment]  # a text file that counts its lines
            try:
                yield from reader
            except UnicodeDecodeError:
                raise InputError(f"{path}:{lines.line + 1}: not text "
                                 "(a candump -L log is ASCII)") from None
            except (ValueError, IndexError, TypeError) as e:
                raise InputError(f"{path}:{lines.line}: not a candump -L line "
                                 f"'(sec.usec) iface ID#DATA' ({e})") from None
        finally:
            f.close()
        return
    n = 0
    try:
        for m in can.LogReader(path):
            n += 1
            yield m
    except OSError as e:
        raise InputError(f"{path}: {e.strerror or e}") from None
    except Exception as e:  # python-can's readers raise what their parser hits
        raise InputError(f"{path}: record {n + 1}: cannot read it as a "
                         f"{Path(path).suffix or 'log'} file ({type(e).__name__}: {e})") from None


def guard(prog: str, fn: Callable[..., int], *args: Any) -> int:
    """Run main's body; a bad file or value ends as one line and exit 2."""
    try:
        return fn(*args)
    except InputError as e:
        msg = str(e)
    except BrokenPipeError:   # prog ... | head
        try:
            sys.stdout = open(os.devnull, "w")
        except OSError:
            pass
        return 0
    except OSError as e:
        where = e.filename if e.filename is not None else ""
        msg = f"{where}: {e.strerror or e}" if where else f"{e.strerror or e}"
    except UnicodeDecodeError as e:
        msg = f"not text: {e.reason} at byte {e.start}"
    except (ValueError, OverflowError) as e:
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
    print(f"{prog}: {msg}", file=sys.stderr)
    return USAGE_ERROR
