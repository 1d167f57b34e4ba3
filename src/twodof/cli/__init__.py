"""Command line: ``twodof design | analyze | design-robot | excite | identify | scenarios |
simulate | discretize | export | accept | run | log convert | reproduce``.

Thin by design: parse, call the public API, print. The error contract, one
for every command:

- bad input of any kind (a library error, an unreadable or malformed file,
  a number out of range, a failed numerical step on the user's data, memory
  exhausted by the request) is one line on stderr, ``twodof: error: ...``
  naming the field or argument, and exit status 2; warnings raised on the
  way are folded into that line, or printed one line each on success;
- Ctrl-C is one line and status 130, SIGTERM one line and 143: both are held
  from the program's first line (twodof._start, twodof._signals) until the
  imports are done;
- a bug (an exception no input should cause) is one line and status 1
  (``TWODOF_DEBUG=1`` shows its traceback).

Only the standard library is imported at module level.
"""

from __future__ import annotations

import sys

from .. import _signals

if sys.argv[:1] == ["-m"]:     # `python -m twodof.cli`: this package is imported before its
    _signals.hold()            # __main__ runs, so the hold comes before the imports here

import argparse  # noqa: E402
import importlib  # noqa: E402
import os  # noqa: E402
import signal  # noqa: E402
import warnings  # noqa: E402

from ._common import (
    EXIT_BUG,
    EXIT_INT,
    EXIT_PIPE,
    EXIT_TERM,
    EXIT_USAGE,
    CLIError,
    Progress,
    Terminated,
    _Help,
    _Parser,
    command,
    threading_main,
)

__all__ = ["main", "build_parser", "CLIError", "Progress"]

#: the command modules, in the order `twodof --help` lists them; each has ABOUT (its
#: commands' descriptions) and add(sub, command) (their parsers and handlers)
COMMANDS = ("design", "analyze", "design_robot", "excite", "identify", "robots", "scenarios",
            "simulate", "sweep", "tune", "discretize", "export", "accept", "run", "log",
            "reproduce", "warm")


def _modules():
    return [importlib.import_module(f".{m}", __name__) for m in COMMANDS]


def build_parser() -> argparse.ArgumentParser:
    """The command line's parser: every command module's parsers, in COMMANDS' order."""
    from .. import __version__
    p = _Parser(prog="twodof", formatter_class=_Help,
                description="LQR-optimal Two-Degree-of-Freedom position control of robot "
                            "manipulators: design, analyze, simulate, digitize, run.",
                epilog="Run `twodof COMMAND --help` for a command's options. Bad input is one "
                       "line on stderr and exit status 2.")
    p.add_argument("--version", action="version", version=f"twodof {__version__}")
    sub = p.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")
    for m in _modules():
        m.add(sub, command)
    return p


def about() -> dict:
    """{command: its description} of every command."""
    out = {}
    for m in _modules():
        out.update(m.ABOUT)
    return out


# ------------------------------------------------------------------ the error contract

def _input_errors():
    """Exception types that mean bad input (or a request too large), not a bug.

    The numeric errors of numpy and scipy (overflow, a singular matrix) come from the
    input's numbers and count; a plain ValueError does not: every check of the input
    raises a TwoDOFError naming the field, so an unnamed ValueError is a check this code
    lacks (or a bug), reported as an internal error (exit 1).
    """
    import numpy as np

    from ..errors import TwoDOFError
    return (TwoDOFError, CLIError, OSError, MemoryError, RecursionError, ArithmeticError,
            np.linalg.LinAlgError)


def _one_line(e) -> str:
    msg = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
    if isinstance(e, MemoryError):
        msg = "not enough memory for this request" + (f" ({msg})" if msg != "MemoryError" else "")
    elif isinstance(e, RecursionError):
        msg = "input nested too deeply"
    elif isinstance(e, OSError) and getattr(e, "filename", None) and e.strerror:
        msg = f"{e.filename}: {e.strerror}"
    return msg


def _on_sigterm(signum, frame):
    raise Terminated()


def _import_heavy():
    """Import numpy, scipy, numba and the engine (with SIGINT and SIGTERM held by main: an
    import cut by KeyboardInterrupt can leave an extension half-initialized, seen as a
    crash at exit)."""
    import numpy  # noqa: F401
    import scipy.linalg  # noqa: F401

    from .. import sim  # noqa: F401  (numba and the engine)


#: seconds between two "still compiling" lines: a log or terminal is never silent longer
COMPILE_TICK = 8.0


def _notice_compiles():
    """Say on stderr (any stream: a terminal, a pipe, a CI log) when the first run of a
    robot kind compiles a module, a line every COMPILE_TICK s while it compiles, and when
    it is done. TWODOF_COMPILE_NOTICES=0 turns them off (the test suite does: its checks
    of stderr are of the error contract's one line)."""
    from .. import specialize
    if os.environ.get("TWODOF_COMPILE_NOTICES", "1") == "0":
        return
    import threading
    import time

    def notice(text, done):
        t0 = time.monotonic()
        what = text.removeprefix("compiling ").split(":")[0]
        print(f"twodof: {text}", file=sys.stderr, flush=True)

        def tick():
            while True:
                time.sleep(0.5)
                el = time.monotonic() - t0
                if done():
                    print(f"twodof: compiled {what} in {el:.0f} s (cached from now on)",
                          file=sys.stderr, flush=True)
                    return
                if el >= tick.next:
                    tick.next += COMPILE_TICK
                    print(f"twodof: still compiling {what} ({el:.0f} s)", file=sys.stderr,
                          flush=True)
        tick.next = COMPILE_TICK
        threading.Thread(target=tick, name="twodof-compile-notice", daemon=True).start()
    specialize.on_compile = notice


def main(argv=None) -> int:
    """The command line; returns the exit status.

    The caller's SIGINT and SIGTERM handlers are as they were when it returns: a test run
    (pytest) that called it stays stoppable by SIGTERM, and the console script's are
    twodof._start's hold, so a signal on the way out is held, not a traceback.

    Nothing is raised for bad input: the error contract of the module docstring turns
    every exception into one line on stderr and an exit status.

    Parameters
    ----------
    argv : list of str, optional
        The arguments after ``twodof`` (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status: 0 success; 2 bad input (``twodof: error: ...``), a safety stop
        or an unexpected divergence; 1 an internal error; 130 Ctrl-C; 143 SIGTERM; 141
        a closed output pipe.
    """
    if not threading_main():
        return _main(argv, False)
    old = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        return _main(argv, True)
    finally:
        _signals.hold()
        for s, h in old.items():
            signal.signal(s, signal.SIG_DFL if h is None else h)


def _main(argv, main_thread: bool) -> int:
    if main_thread:                 # already held by the console script (twodof._start)
        _signals.hold()
    caught = []
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                parser = build_parser()
                args = parser.parse_args(argv)
                if getattr(args, "blas_threads", None):     # before numpy loads OpenBLAS
                    os.environ.setdefault("OPENBLAS_NUM_THREADS", str(args.blas_threads))
                if args.command is not None:
                    _import_heavy()
                    _notice_compiles()
            finally:
                held = _signals.release(_on_sigterm) if main_thread else None
            if args.command is None:
                parser.print_help()
                return 0
            if held == signal.SIGINT:
                raise KeyboardInterrupt
            if held == signal.SIGTERM:
                raise Terminated()
            code = args.func(args)
        for w in _unique(caught):
            print(f"twodof: warning: {_warning_text(w)}", file=sys.stderr)
        return code
    except KeyboardInterrupt:
        print("twodof: interrupted", file=sys.stderr)
        return EXIT_INT
    except Terminated:
        print("twodof: terminated", file=sys.stderr)
        return EXIT_TERM
    except BrokenPipeError:
        # the reader went away (`twodof ... | head`): stop quietly, as a shell tool would;
        # stdout goes to /dev/null so that Python's flush at exit cannot fail again
        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError):
            pass
        return EXIT_PIPE
    except Exception as e:   # noqa: BLE001 - every exception becomes one line
        try:
            bad_input = isinstance(e, _input_errors())
        except Exception:    # noqa: BLE001 - numpy itself failed to import
            bad_input = isinstance(e, (OSError, MemoryError))
        if not bad_input and os.environ.get("TWODOF_DEBUG"):
            raise
        msg = _one_line(e)
        ws = _unique(caught)
        if ws:
            msg += f" (warning: {_warning_text(ws[0])})"
        if bad_input:
            print(f"twodof: error: {msg}", file=sys.stderr)
            return EXIT_USAGE
        print(f"twodof: internal error: {type(e).__name__}: {msg} (set TWODOF_DEBUG=1 for a "
              "traceback)", file=sys.stderr)
        return EXIT_BUG


def _warning_text(w) -> str:
    return str(w.message).strip().splitlines()[0] if str(w.message).strip() else \
        w.category.__name__


def _unique(ws):
    seen, out = set(), []
    for w in ws or ():
        t = _warning_text(w)
        if t not in seen:
            seen.add(t)
            out.append(w)
    return out
