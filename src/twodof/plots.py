"""Frequency-response figures in the layout of the dissertation (figs. 3.8,
4.3, 4.7, 4.10, 5.3). Object-oriented matplotlib (no pyplot state), so it
is safe in libraries, threads and headless CI.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from . import __version__
from ._io import atomic_write

from .analysis import Loop, default_omega
from .tf import TransferFunction

__all__ = ["loop_gain_figure", "sensitivity_figure", "analysis_figure", "error_response_figure",
           "time_response_figure", "poles_figure", "save"]

_STYLE = {"2DOF": dict(color="C0", lw=2.0), "PD": dict(color="C3", ls="--"),
          "PID": dict(color="C2", ls="-."), "W_s": dict(color="k", ls=":", lw=1.5)}


def _db(x):
    return 20 * np.log10(np.maximum(np.abs(x), 1e-300))


def _axes(fig, title):
    ax = fig.add_subplot(1, 1, 1)
    ax.set_xscale("log")
    ax.grid(True, which="both", alpha=0.3)
    ax.set_xlabel("frequency ω (rad/s)")
    ax.set_title(title)
    return ax


def loop_gain_figure(loops: dict, W_s: TransferFunction | None = None, omega=None,
                     title: str = "Loop gain |L(jω)|") -> Figure:
    """|L(jω)| of several controllers on one plant, with |W_s| (figs. 3.8, 4.3, 4.7).

    Parameters
    ----------
    loops : dict
        Label -> :class:`~twodof.analysis.Loop`, in the order of the legend; the
        labels "2DOF", "PD" and "PID" get the dissertation's line styles.
    W_s : TransferFunction, optional
        The disturbance weight W_s(s) of (3.26)–(3.29), drawn dotted.
    omega : array_like, optional
        Frequencies, rad/s; default :func:`~twodof.analysis.default_omega` of the first
        loop (1500 points).
    title : str
        The axes' title.

    Returns
    -------
    matplotlib.figure.Figure
        Magnitudes in dB over ω on a log axis, with the 0 dB line.

    References
    ----------
    Bisso (1999), (3.12), (3.29), figs. 3.8, 4.3, 4.7.
    """
    first = next(iter(loops.values()))
    omega = default_omega(first, 1500) if omega is None else omega
    fig = Figure(figsize=(7, 4.2), layout="constrained")
    ax = _axes(fig, title)
    for label, lp in loops.items():
        ax.plot(omega, _db(lp.L.freqresp(omega)), label=f"|L| {label}",
                **_STYLE.get(label, {}))
    if W_s is not None:
        ax.plot(omega, _db(W_s.freqresp(omega)), label="|W_s| (disturbance weight)", **_STYLE["W_s"])
    ax.axhline(0, color="0.5", lw=0.8)
    ax.set_ylabel("magnitude (dB)")
    ax.legend(loc="best")
    return fig


def sensitivity_figure(loops: dict, omega=None, title: str = "Sensitivity |S(jω)|") -> Figure:
    """|S(jω)| with its peak ‖S‖∞ marked (fig. 5.3).

    Each loop's legend entry gives ‖S‖∞ (3.17) and its frequency; a dotted line marks
    the bound ‖S‖∞ = 2 (6 dB) of (3.19).

    Parameters
    ----------
    loops : dict
        Label -> :class:`~twodof.analysis.Loop`.
    omega : array_like, optional
        Frequencies, rad/s; default :func:`~twodof.analysis.default_omega` of the first
        loop (1500 points).
    title : str
        The axes' title.

    Returns
    -------
    matplotlib.figure.Figure

    References
    ----------
    Bisso (1999), (3.8), (3.17), (3.19), fig. 5.3.
    """
    first = next(iter(loops.values()))
    omega = default_omega(first, 1500) if omega is None else omega
    fig = Figure(figsize=(7, 4.2), layout="constrained")
    ax = _axes(fig, title)
    for i, (label, lp) in enumerate(loops.items()):
        pk = lp.S_peak
        line, = ax.plot(omega, _db(lp.S.freqresp(omega)),
                        label=f"|S| {label}  (‖S‖∞ = {pk.value:.4f} at {pk.omega:.3g} rad/s)",
                        **_STYLE.get(label, {"color": f"C{i}"}))
        ax.plot([pk.omega], [_db(pk.value)], "o", color=line.get_color())
    ax.axhline(_db(2.0), color="0.4", ls=":", lw=1, label="‖S‖∞ = 2 (6 dB), (3.19)")
    ax.set_ylabel("magnitude (dB)")
    ax.legend(loc="lower right", fontsize=8)
    return fig


def analysis_figure(lp: Loop, W_s: TransferFunction | None = None, omega=None,
                    extra: dict | None = None, title: str = "Loop analysis") -> Figure:
    """|L|, |S|, |C| (and |W_s|) of one loop, plus |L| of comparison loops.

    Two rows: |L| (with |W_s| and the comparison loops' |L|) above; |S| with its peak
    ‖S‖∞ marked, |C| and the 6 dB line of (3.19) below.

    Parameters
    ----------
    lp : Loop
        The loop (:class:`~twodof.analysis.Loop`).
    W_s : TransferFunction, optional
        The disturbance weight W_s(s) of (3.26)–(3.29).
    omega : array_like, optional
        Frequencies, rad/s; default :func:`~twodof.analysis.default_omega` of `lp`
        (1500 points).
    extra : dict, optional
        Label -> Loop whose |L| is drawn beside `lp`'s.
    title : str
        The upper axes' title.

    Returns
    -------
    matplotlib.figure.Figure

    References
    ----------
    Bisso (1999), (3.8), (3.9), (3.12), (3.19), (3.29).
    """
    omega = default_omega(lp, 1500) if omega is None else omega
    fig = Figure(figsize=(8, 6), layout="constrained")
    ax1 = fig.add_subplot(2, 1, 1)
    ax2 = fig.add_subplot(2, 1, 2, sharex=ax1)
    for ax in (ax1, ax2):
        ax.set_xscale("log")
        ax.grid(True, which="both", alpha=0.3)
        ax.set_ylabel("magnitude (dB)")
    ax1.plot(omega, _db(lp.L.freqresp(omega)), label=f"|L| {lp.name}", **_STYLE["2DOF"])
    for label, other in (extra or {}).items():
        ax1.plot(omega, _db(other.L.freqresp(omega)), label=f"|L| {label}", **_STYLE.get(label, {}))
    if W_s is not None:
        ax1.plot(omega, _db(W_s.freqresp(omega)), label="|W_s|", **_STYLE["W_s"])
    ax1.axhline(0, color="0.5", lw=0.8)
    ax1.legend(loc="best", fontsize=8)
    ax1.set_title(title)
    pk = lp.S_peak
    ax2.plot(omega, _db(lp.S.freqresp(omega)), label=f"|S|, ‖S‖∞ = {pk.value:.4f}", color="C1")
    ax2.plot(omega, _db(lp.C.freqresp(omega)), label="|C|", color="C4")
    ax2.plot([pk.omega], [_db(pk.value)], "o", color="C1")
    ax2.axhline(_db(2.0), color="0.4", ls=":", lw=1)
    ax2.set_xlabel("frequency ω (rad/s)")
    ax2.legend(loc="best", fontsize=8)
    return fig


def error_response_figure(lp: Loop, w0: float, omega=None,
                          title: str = "Tracking error response |e/r(jω)|") -> Figure:
    """|E(jω)| with the notch at the reference frequency (fig. 4.10).

    E = e/r (3.11); a sinusoidal reference of frequency ω0 tracked with zero error
    (p_r = s² + ω0², (3.37)) puts a zero of E at jω0.

    Parameters
    ----------
    lp : Loop
        The loop (:class:`~twodof.analysis.Loop`).
    w0 : float
        The reference's frequency ω0, rad/s, marked by a dashed line.
    omega : array_like, optional
        Frequencies, rad/s; default :func:`~twodof.analysis.default_omega` of `lp`
        (1500 points) and 201 more within ±5 % of `w0`.
    title : str
        The axes' title.

    Returns
    -------
    matplotlib.figure.Figure

    References
    ----------
    Bisso (1999), (3.11), (3.37), fig. 4.10.
    """
    if omega is None:
        omega = np.unique(np.concatenate([default_omega(lp, 1500),
                                          w0 * (1 + np.linspace(-0.05, 0.05, 201))]))
    fig = Figure(figsize=(7, 4.2), layout="constrained")
    ax = _axes(fig, title)
    ax.plot(omega, _db(lp.E.freqresp(omega)), color="C0", label="|e/r|")
    ax.axvline(w0, color="C3", ls="--", lw=1, label=f"ω0 = {w0:g} rad/s")
    ax.set_ylabel("magnitude (dB)")
    ax.legend(loc="best")
    return fig


#: the metadata key each format keeps its producer in (twodof's signature, see _io)
_PRODUCER = {"png": "Software", "pdf": "Creator", "svg": "Creator", "eps": "Creator",
             "ps": "Creator"}


def save(fig: Figure, path, *, user_path: bool = False) -> Path:
    """Write a figure atomically (format from the suffix, PNG at 120 dpi), its metadata
    naming twodof. With `user_path`, an existing file is replaced only if twodof wrote it
    and the directory must exist.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or Path
        Where to write it; the suffix gives the format (none: PNG). PNG, PDF, SVG, EPS
        and PS carry "twodof <version>" as their producer.
    user_path : bool
        `path` was named by the user: its directory must exist and a file already
        there is replaced only if twodof wrote it. Without, missing directories are
        created.

    Returns
    -------
    Path
        `path`.

    Raises
    ------
    OutputError
        With `user_path`, a missing directory or an existing file twodof did not write;
        in any case, a target that is a directory, symbolic link, FIFO or device.
    """
    path = Path(path)
    fmt = path.suffix[1:].lower() or "png"
    meta = {_PRODUCER[fmt]: f"twodof {__version__}"} if fmt in _PRODUCER else None
    return atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=120, format=fmt,
                                                       metadata=meta), user_path=user_path)


def _label_color(name, res, i):
    """A result's label and colour: its controller kind's (or its entry's label)."""
    # the controller kinds (+0.5 s, scipy.signal): only a simulated result has one; the
    # loop figures of `twodof analyze` need none
    from .control import kinds
    label = res.meta.get("label") or name
    try:
        color = kinds.get(res.meta.get("kind", name)).color
    except kinds.ControllerKindError:
        color = f"C{i}"
    return label, color


def time_response_figure(results: dict, title: str = "", joints=None) -> Figure:
    """Error e = r − q and control effort u per joint (rows), one column per
    controller, y axes shared per row — the layout of figs. 3.10–3.12, 4.4–4.6,
    4.8, 4.9, 4.11–4.14, 5.4, 5.5 side by side. Events are dashed lines. A run
    that diverged keeps its own y axis and says when it diverged.

    Parameters
    ----------
    results : dict
        Column title -> :class:`~twodof.sim.results.SimResult`, in column order (at least
        one); of a batch, the first variant is drawn. The column's title and colour are
        the result's label and controller kind's colour where it has them.
    title : str
        The figure's title; empty: none.
    joints : sequence of int, optional
        The joints (indices) to draw, two rows each; default every joint whose error or
        torque is nonzero in some run (joint 0 if none is).

    Returns
    -------
    matplotlib.figure.Figure
        Errors in rad (m for a joint whose name starts with "d"), torques in N m (N),
        over time in s.

    References
    ----------
    Bisso (1999), figs. 3.10–3.12, 4.4–4.6, 4.8, 4.9, 4.11–4.14, 5.4, 5.5.
    """
    names = list(results)
    first = results[names[0]]
    if joints is None:      # a joint held at zero error and zero effort in every run says nothing
        joints = [j for j in range(first.n) if any(
            np.any(np.nan_to_num(np.asarray(r.e if not r.batch else r.e[0])[:, j]) != 0) or
            np.any(np.nan_to_num(np.asarray(r.u if not r.batch else r.u[0])[:, j]) != 0)
            for r in results.values())] or [0]
    joints = list(joints)
    rows = 2 * len(joints)
    fig = Figure(figsize=(3.6 * len(names) + 1.2, 1.9 * rows + 0.8), layout="constrained")
    axes = fig.subplots(rows, len(names), sharex=True, squeeze=False)
    healthy = [c for c, nm in enumerate(names) if "diverged_at" not in results[nm].meta]
    for row in range(rows):
        for c in healthy[1:]:
            axes[row, c].sharey(axes[row, healthy[0]])
    used = set()
    for c, name in enumerate(names):
        res = results[name]
        head, color = _label_color(name, res, c)
        if color in used:                       # two entries of one kind: tell them apart
            color = f"C{(c + 5) % 10}"
        used.add(color)
        e, u = (res.e, res.u) if not res.batch else (res.e[0], res.u[0])
        for k, j in enumerate(joints):
            jn = res.joint_names[j]
            unit = "m" if jn.startswith("d") else "rad"
            for ax, data, ylabel in ((axes[2 * k, c], e[:, j], f"e {jn} ({unit})"),
                                     (axes[2 * k + 1, c], u[:, j],
                                      f"u {jn} ({'N' if unit == 'm' else 'N m'})")):
                ax.plot(res.t, data, color=color, lw=1.1)
                for label, t0 in res.phases.items():
                    if label != "move":
                        ax.axvline(t0, color="0.6", ls="--", lw=0.8)
                        if ax is axes[0, c]:
                            ax.annotate(label.split("@")[0], (t0, 1.0), xycoords=("data",
                                        "axes fraction"), xytext=(2, -2),
                                        textcoords="offset points", va="top", fontsize=7,
                                        color="0.35")
                ax.grid(True, alpha=0.3)
                if c == 0:
                    ax.set_ylabel(ylabel)
        if "diverged_at" in res.meta:
            td = res.meta["diverged_at"][0]
            head += f" — diverged at {td:.2f} s"
            for row in range(rows):
                axes[row, c].axvline(td, color="C3", lw=1.2)
        axes[0, c].set_title(head)
        axes[-1, c].set_xlabel("time (s)")
    if title:
        fig.suptitle(title)
    return fig


def poles_figure(robot, t) -> Figure:
    """Open-loop poles of the time-varying plant (3.67) over time (fig. 3.9).

    Parameters
    ----------
    robot : TimeVarying2
        The plant (:class:`~twodof.robots.tv2.TimeVarying2`, or anything with
        ``open_loop_poles(t)`` returning shape (len(t), 2)).
    t : array_like
        Times, s.

    Returns
    -------
    matplotlib.figure.Figure
        The two poles' paths in the complex plane, rad/s. The title names the poles of
        the dissertation's example, sin(0.5t)(cos 3t ± j sin 3t), whatever the robot's
        parameters.

    References
    ----------
    Bisso (1999), (3.67), fig. 3.9.
    """
    p = robot.open_loop_poles(np.asarray(t, float))
    fig = Figure(figsize=(5, 4.6), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    ax.plot(p[:, 0].real, p[:, 0].imag, color="C0", lw=1)
    ax.plot(p[:, 1].real, p[:, 1].imag, color="C0", lw=1)
    ax.axvline(0, color="k", lw=0.8)
    ax.axhline(0, color="k", lw=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("Re")
    ax.set_ylabel("Im")
    ax.set_title("Fig. 3.9 — open-loop poles sin(0.5t)(cos 3t ± j sin 3t)")
    ax.grid(True, alpha=0.3)
    return fig
