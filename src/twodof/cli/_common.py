"""What the commands share: the argument parser with one-line errors, the help format,
number and path arguments, progress lines, the results folder of a scenario."""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
import textwrap
import time

from .. import _text
from .._io import safe_name  # noqa: F401  (the commands' file names)

EXIT_USAGE, EXIT_BUG, EXIT_INT, EXIT_TERM, EXIT_PIPE = 2, 1, 130, 143, 141


PLOT_FORMATS = ("png", "pdf", "svg")


METHODS = ("impulse", "zoh", "forward", "backward", "tustin", "matched")


#: the longest polynomial accepted on the command line (degree 20)
MAX_COEFFICIENTS = _text.MAX_COEFFICIENTS


class CLIError(ValueError):
    """A command-line argument is malformed."""


class Terminated(BaseException):
    """SIGTERM arrived."""


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (its default prints the usage too), and an unknown
    option named even when required ones are missing (argparse reports those first)."""

    def error(self, message):
        raise CLIError(message)

    def parse_known_args(self, args=None, namespace=None):
        try:
            return super().parse_known_args(args, namespace)
        except CLIError as e:
            if "required" not in str(e):
                raise
            extras = self._unknown(args)
            if extras:
                raise CLIError(f"unrecognized arguments: {' '.join(extras)}") from None
            raise

    def _unknown(self, args):
        """The arguments that look like options this parser does not have (by name or as
        the unique abbreviation argparse accepts)."""
        opts = self._option_string_actions
        out = []
        for a in args or ():
            name = str(a).split("=", 1)[0]
            if re.match(r"--?[A-Za-z]", name) and name not in opts and not (
                    name.startswith("--") and any(o.startswith(name) for o in opts)):
                out.append(a)
        return out


class _Help(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Defaults shown where there is one to show: not for required options, options
    without a default, flags, or help that states its default itself."""

    def _get_help_string(self, action):
        h = action.help or ""
        if action.required or action.default in (None, False, argparse.SUPPRESS) or \
                "default" in h:
            return h
        return super()._get_help_string(action)


# ------------------------------------------------------------------ argument parsing

#: the parameters of every command module's ``add`` (filled in by :func:`add_doc`)
ADD_PARAMETERS = """sub : argparse._SubParsersAction
        The ``twodof`` parser's subcommands (its ``add_subparsers()``).
    command : callable
        ``twodof.cli._common.command(sub, name, about, legend="", **kw)``: a command's
        parser with the help format and its description from ``ABOUT``."""


def add_doc(add):
    """A command module's ``add``, its docstring's ``%(add_parameters)s`` filled in (the
    same two parameters in every module: written once)."""
    add.__doc__ = add.__doc__.replace("%(add_parameters)s", ADD_PARAMETERS)
    return add


def parse_coefficients(text: str, name: str) -> list[float]:
    """Coefficients from "4.2359 0 0", "4.2359,0,0" or "[4.2359, 0, 0]" (twodof._text)."""
    return _text.parse_coefficients(text, name, CLIError)


def _positive(name, lo=0.0, hi=math.inf, unit=""):
    def conv(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not math.isfinite(v) or v <= lo or v > hi:
            rng = f"> {lo:g}" if hi == math.inf else f"in ({lo:g}, {hi:g}]"
            raise argparse.ArgumentTypeError(f"{name} must be finite and {rng}{unit}, got "
                                             f"{text!r}")
        return v
    return conv


def _floats(name, count):
    def conv(text):
        try:
            vals = parse_coefficients(text, name)
        except CLIError as e:
            raise argparse.ArgumentTypeError(str(e)) from None
        if len(vals) != count:
            raise argparse.ArgumentTypeError(f"{name} needs {count} numbers, got {len(vals)}")
        return vals
    return conv


def _plot_path(name):
    def conv(text):
        suffix = text.rsplit(".", 1)[-1].lower() if "." in text else ""
        if suffix not in PLOT_FORMATS:
            raise argparse.ArgumentTypeError(f"{name} must end in .{', .'.join(PLOT_FORMATS)}, "
                                             f"got {text!r}")
        return text
    return conv


def _poly_text(p, var="s") -> str:
    from .. import poly
    return poly.to_text(p, var)


def _roots_text(z) -> str:
    import numpy as np
    return ", ".join(f"{v.real:.6g}" if abs(v.imag) < 1e-12 else f"{v.real:.6g}{v.imag:+.6g}j"
                     for v in np.asarray(z))


def _robot_arg(text: str, lock):
    """A shipped robot name, a robot file (.toml: the nominal set) or a URDF file."""
    from .. import robots
    if text.lower().endswith(".toml"):
        if lock:
            raise CLIError("--lock applies to a URDF file; a robot file names its own")
        return robots.load(text, "nominal")
    if text.endswith(".urdf") or "/" in text or os.sep in text:
        return robots.from_urdf(text, lock=lock)
    if lock:
        raise CLIError("--lock applies to a URDF file; a shipped arm has its own")
    if text not in robots.available():
        raise CLIError(f"no robot {text!r}: a URDF file (.urdf) or one of "
                       f"{', '.join(robots.available())}")
    return robots.load(text, "nominal")


def _per_joint_arg(text, name, n):
    from .._tables import per_joint
    vals = per_joint(parse_coefficients(text, name), n, name,
                     lambda msg: CLIError(f"{name}: one value or {n} (one per joint)"))
    if any(not (0 < v <= 1e15) for v in vals):
        raise CLIError(f"{name}: values must be in (0, 1e15]")
    return vals.tolist()


def _finite(o):
    """JSON-ready: numpy scalars as Python numbers, infinities (an unlimited margin) as
    null."""
    if isinstance(o, dict):
        return {k: _finite(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_finite(v) for v in o]
    if hasattr(o, "item") and not isinstance(o, (str, bytes)):
        o = o.item()
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return o


class Progress:
    """Progress on stderr: a redrawn bar on a terminal, a few plain lines in a log."""

    def __init__(self, label: str, stream=None):
        self.label, self.stream = label, stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.t0 = time.monotonic()
        self.shown = False
        self.last = -math.inf

    #: a log (not a terminal) gets a line at most this often (s), and the last one
    LOG_EVERY = 2.0

    def __call__(self, frac: float):
        el = time.monotonic() - self.t0
        if el < 0.5 and not self.shown and frac < 1:
            return
        if self.tty:
            filled = int(30 * frac)
            self.stream.write(f"\r{self.label:<24} [{'#' * filled}{'.' * (30 - filled)}] "
                              f"{100 * frac:5.1f}% {el:6.1f} s")
            if frac >= 1:
                self.stream.write("\n")
        elif frac >= 1 or el - self.last >= self.LOG_EVERY:
            # by time, not by fraction: lines of one instant say nothing a log reader wants
            self.stream.write(f"{self.label}: {100 * frac:.0f}% ({el:.1f} s)\n")
            self.last = el
        else:
            return
        self.shown = True
        self.stream.flush()


def results_dir(out, scn):
    """out/<scenario file's stem>, claimed by this scenario: a folder another scenario's
    results are in is refused, not overwritten."""
    from pathlib import Path
    d = Path(out) / safe_name(scn.stem)
    mark = d / ".twodof-scenario"
    if mark.exists():
        owner = mark.read_text(encoding="utf-8", errors="replace").strip()
        if owner != scn.origin:
            raise CLIError(f"{d} holds the results of {owner}, not {scn.origin}: give "
                           "another --out")
    else:
        from .._io import atomic_write_text
        atomic_write_text(mark, scn.origin + "\n")
    return d


def threading_main() -> bool:
    """Signal handlers can be set only from the main thread (tests call main() too)."""
    import threading
    return threading.current_thread() is threading.main_thread()


def _command_text(args, name, positional):
    """The command as given (its non-default options), for the files' first line."""
    import shlex
    parts = ["twodof", name] + [str(getattr(args, p)) for p in positional]
    for k, v in vars(args).items():
        if k in positional or k in ("func", "command", "blas_threads") or v is None or \
                v is False:
            continue
        default = _DEFAULTS.get((name, k))
        if default is not None and v == default:
            continue
        parts += [f"--{k.replace('_', '-')}"] + ([] if v is True else [str(v)])
    return shlex.join(parts)


#: defaults of excite's and identify's options, left out of the command text
_DEFAULTS = {("excite", "harmonics"): 5, ("excite", "period"): 10.0, ("excite", "periods"): 2,
             ("excite", "rate"): 1000.0, ("excite", "range"): 0.5, ("excite", "rho"): "1e11",
             ("excite", "sigma"): "1e4", ("excite", "seed"): 0, ("identify", "torque"): "held",
             ("identify", "min_speed"): 0.05}


def _robot_and_lock(args):
    from .. import robots
    lock = [t for t in re.split(r"[\s,]+", getattr(args, "lock", None) or "") if t]
    robot = _robot_arg(args.robot, lock)
    if not lock and robot.name in robots.ARMS and args.robot == robot.name:
        lock = list(robots.ARMS[robot.name][1])
    return robot, lock


def command(sub, name: str, about: dict, legend: str = "", **kw):
    """A command's parser: its help line, its description (`about[name]`, then `legend`
    as it is laid out), the help format."""
    text = textwrap.fill(about[name], 79) + (f"\n\n{legend}" if legend else "")
    return sub.add_parser(name, formatter_class=_Help, description=text, **kw)
