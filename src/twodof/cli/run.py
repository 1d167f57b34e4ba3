"""`twodof run`: a scenario's digital controllers in the fixed-rate loop of appendix C."""

from __future__ import annotations

import signal
import sys
import time

from ._common import (add_doc, 
    EXIT_INT,
    EXIT_TERM,
    EXIT_USAGE,
    CLIError,
    Terminated,
    _positive,
    results_dir,
    safe_name,
    threading_main,
)

ABOUT = {
    "run": (
        "Run a scenario's digital controllers in the fixed-rate loop of appendix C "
        'against the simulated robot: absolute deadlines, optional SCHED_FIFO, CPU '
        'pinning and locked memory, a safety policy, and a log streamed to disk '
        '(.stream, then .csv and .mat). Missed deadlines are counted (a warning past 5 '
        'percent); --max-misses K makes K in a row a safety fault.'),
}


@add_doc
def add(sub, command):
    """Register `run` in the subcommands `sub`: its parser, options and handler.

    The handler, ``cmd_run``, is set as the parsed options' ``func``.

    Parameters
    ----------
    %(add_parameters)s
    """
    rn = command(sub, "run", ABOUT,
                        help="run a scenario's digital controllers in the real-time loop against "
                             "the simulated robot")
    rn.add_argument("scenario", help="scenario name or .toml")
    rn.add_argument("--rate", type=_positive("--rate", hi=20000.0, unit=" Hz"), default=1000.0,
                    help="loop rate, Hz")
    rn.add_argument("--duration", type=_positive("--duration", hi=86400.0, unit=" s"),
                    help="s (default: the scenario's)")
    rn.add_argument("--controller", default="2dof", help="a controller of the scenario")
    rn.add_argument("--log", default=None,
                    help="log path without suffix (writes .csv and .mat; default "
                         "results/<scenario>/run-<controller>-<date>-<time>); an existing "
                         "log is never overwritten")
    rn.add_argument("--no-realtime", action="store_true",
                    help="run the cycles back to back instead of on deadlines")
    rn.add_argument("--rt-priority", type=int, default=None, metavar="N",
                    help="SCHED_FIFO priority of the loop thread (1..99); a warning, not a "
                         "failure, where the OS refuses it")
    rn.add_argument("--cpu", type=int, default=None, metavar="K",
                    help="pin the loop thread to CPU K")
    rn.add_argument("--no-mlock", action="store_true",
                    help="do not lock the process's memory (mlockall)")
    rn.add_argument("--safe-action", choices=("zero", "hold", "stop"), default=None,
                    help="what a safety fault applies (default: the scenario's [safety], "
                         "else hold)")
    rn.add_argument("--max-misses", type=int, default=None, metavar="K",
                    help="consecutive missed deadlines that are a safety fault (default: "
                         "[safety] misses, else 0: never, the robot being simulated)")
    rn.set_defaults(func=cmd_run)


#: the fraction of missed deadlines above which `twodof run` warns that the machine did
#: not hold the rate
MISS_WARNING = 0.05


def cmd_run(args):
    """Run `twodof run`: a scenario's digital controllers in the fixed-rate loop.

    The loop of appendix C against the scenario's robot simulated as hardware
    (:func:`twodof.runtime.run.prepare_run`), on absolute deadlines (or back to back
    with ``--no-realtime``), under the safety policy of
    :func:`twodof.runtime.run.safety_policy`, its log streamed to disk (default a new
    ``results/<scenario>/run-<controller>-<date>-<time>``, never an existing one). A
    start line on stderr, then the statistics: cycles, missed deadlines, cycle and
    wake-up times, the log files. A signal during the loop ends it after the cycle under
    way, the log complete.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options: ``scenario``, ``rate`` (Hz), ``duration`` (s, default the
        scenario's), ``controller``, ``log`` (a path without suffix), ``no_realtime``,
        ``rt_priority``, ``cpu``, ``no_mlock``, ``safe_action`` ("zero", "hold",
        "stop"), ``max_misses``.

    Returns
    -------
    int
        The exit status: 0; 130 (SIGINT) or 143 (SIGTERM) when a signal stopped the run;
        2 after a safety stop (one line on stderr each). More than 5 % of the deadlines
        missed is a warning, not a failure.

    Raises
    ------
    CLIError
        A controller the scenario does not have, a duration and rate that make no cycle
        or more than 1e8, or a negative ``--max-misses``.
    ScenarioError
        An unknown scenario, a cascade entry, or a design that fails.
    RealtimeError
        ``--rt-priority`` out of range, or a ``--cpu`` this process may not run on.
    LogError
        The log exists, or cannot be written.
    SafetyError
        A [safety] table that cannot be applied to the robot.
    HardwareError
        A torque command that is not finite, or the simulated robot diverged.

    References
    ----------
    Bisso (1999), sec. 4.4.4, appendix C.
    """
    loop, policy, duration, log, scn = _prepare(args)
    _hold_signals_after_the_loop()
    rep = loop.run(duration, realtime=not args.no_realtime,
                   on_start=lambda rt: _started(args, rt, policy, scn, log), safety=policy,
                   rt_priority=args.rt_priority, cpu=args.cpu, lock_memory=not args.no_mlock)
    if rep.interrupted and threading_main():
        # the user asked to stop and the log is complete: a further signal must not kill
        # the process on its way out
        for s in (signal.SIGINT, signal.SIGTERM):
            signal.signal(s, signal.SIG_IGN)
    _print_statistics(args, rep)
    return _outcome(args, rep, loop)


def _prepare(args):
    """(loop, safety policy, duration, log path, scenario) of the command's options,
    each checked before the log is opened."""
    from ..runtime import realtime
    from ..runtime.run import prepare_run, safety_policy
    from ..sim.scenario import load_scenario
    scn = load_scenario(args.scenario)
    if args.controller not in scn.controllers:
        raise CLIError(f"--controller: {scn.origin} has no controller {args.controller!r} (it "
                       f"has {', '.join(scn.controllers)})")
    duration = args.duration or scn.duration
    cycles = duration * args.rate
    if cycles < 1:
        raise CLIError(f"--duration {duration:g} s at --rate {args.rate:g} Hz is no cycle")
    if cycles > 1e8:
        raise CLIError(f"--duration x --rate = {cycles:.3g} cycles, more than the 1e8 a log "
                       "holds")
    if args.log:
        log = args.log
    else:                          # a new log per run: a run never overwrites an old one
        stamp = time.strftime("%Y%m%d-%H%M%S")
        log = str(results_dir("results", scn) / f"run-{safe_name(args.controller)}-{stamp}")
    realtime.validate(args.rt_priority, args.cpu, cli=True)
    if args.max_misses is not None and args.max_misses < 0:
        raise CLIError(f"--max-misses must be >= 0, got {args.max_misses}")
    policy = safety_policy(scn, action=args.safe_action, misses=args.max_misses)
    loop, scn = prepare_run(scn, rate=args.rate, controller=args.controller, log=log)
    loop.keep = False                    # the streamed log is the record
    return loop, policy, duration, log, scn


def _started(args, rt, policy, scn, log):
    """The start line (stderr), once the loop is ready: warnings of refused privileges,
    how deadlines are treated, the log."""
    for w in rt.warnings:
        print(f"twodof: warning: {w}", file=sys.stderr, flush=True)
    # the set-up itself is printed once, in the statistics ("real time  ...")
    how = "real time" if not args.no_realtime else "back to back"
    if not args.no_realtime:
        how += (f", a safety fault after {policy.misses} missed deadlines in a row"
                if policy.misses else ", missed deadlines counted (a fault only with "
                "--max-misses K: the robot is simulated)")
    print(f"running    {scn.stem}, {args.controller}, {args.rate:g} Hz, {how}, log "
          f"{log}.stream", file=sys.stderr, flush=True)


def _hold_signals_after_the_loop():
    """A signal between the loop's exit and the end of this command is part of the
    request that stopped the loop (a double Ctrl-C), or a new one."""
    from ..runtime import loop as loop_mod

    def after_stop(signum, frame):
        if loop_mod._Signals.stopped_by is None:
            raise KeyboardInterrupt if signum == signal.SIGINT else Terminated()
    if threading_main():
        for s in (signal.SIGINT, signal.SIGTERM):
            signal.signal(s, after_stop)


def _print_statistics(args, rep):
    ct = rep.cycle_time
    if not args.no_realtime:
        print(f"real time  {rep.extra['realtime'].text()}")
    print("cycle      " + ("compiled loop without the GIL (wait, read, controllers, log row, "
                             "plant)" if rep.extra["compiled_cycle"] else
                             "Python around the compiled controllers"))
    print(f"cycles     {rep.cycles} at T = {rep.period * 1e3:g} ms")
    print(f"missed     {rep.missed} deadlines ({100 * rep.miss_fraction:.3f} %)")
    print("cycle time " + ", ".join(f"{k} {v * 1e6:.1f} us" for k, v in ct.items()))
    if rep.lateness and not args.no_realtime:
        print("wake-up    " + ", ".join(f"{k} {v * 1e6:.1f} us" for k, v in rep.lateness.items()))
    for f in rep.log_files:
        print(f"log        {f}")


def _outcome(args, rep, loop) -> int:
    """The exit status: 130/143 when a signal stopped the run, 2 after a safety stop (one
    line each); a warning when the machine did not hold the rate."""
    if rep.interrupted:
        during = "" if rep.fault is None else \
            f", during a safety stop: {rep.fault.text(loop.hw.joint_names)}"
        print(f"twodof: stopped by {rep.stop_reason} after {rep.cycles} cycles (all of them in "
              f"the log){during}", file=sys.stderr)
        return EXIT_TERM if rep.stop_reason == "SIGTERM" else EXIT_INT
    if rep.fault is not None:
        print(f"twodof: error: safety stop: {rep.fault.text(loop.hw.joint_names)}",
              file=sys.stderr)
        return EXIT_USAGE
    if not args.no_realtime and rep.miss_fraction > MISS_WARNING:
        # the robot is simulated: a late cycle changes nothing in its run, so this is a
        # statement about the machine, not a failed run (--max-misses makes it one)
        print(f"twodof: warning: {100 * rep.miss_fraction:.1f} % of the deadlines were "
              f"missed: this machine did not hold {args.rate:g} Hz (the simulated robot's "
              "run is the same; --max-misses K makes K in a row a safety fault)",
              file=sys.stderr)
    return 0
