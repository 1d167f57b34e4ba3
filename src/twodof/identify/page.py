"""The identification's HTML page, in the reproduction report's style (report.html):
what was identified from what, measured against predicted torque per joint, residual
histograms, the parameter tables (description, identified, standard deviation, %), the
run's condition number, and the commands that use the result."""

from __future__ import annotations

import math

import numpy as np

from .._html import CSS as _CSS
from .._html import esc, table
from .._html import stamp as _stamp

__all__ = ["page", "figures", "SIGNATURE"]

SIGNATURE = "<!-- twodof identify page -->"


def _n(v, spec=".6g"):
    from ..report.html import num       # the report package (+0.2 s): only its number format
    return num(v, spec) if v is not None and np.isfinite(v) else "—"


def figures(ident, motion=None) -> dict:
    """{file name: matplotlib Figure}: torques, residuals and (with `motion`) positions.

    Parameters
    ----------
    ident : Identification
        The identification (:class:`twodof.identify.pipeline.Identification`).
    motion : Motion, optional
        The identified robot simulated beside the validation log
        (:func:`twodof.identify.validate.simulated_beside`).

    Returns
    -------
    dict
        ``identify_torques.png`` (measured and predicted torque per moving joint, N m,
        on the identification log and the validation log if any),
        ``identify_residuals.png`` (histograms of the residual per joint, N m) and, with
        `motion`, ``identify_motion.png`` (logged and simulated positions) ->
        ``matplotlib.figure.Figure``; the caller saves them.
    """
    from matplotlib.figure import Figure    # matplotlib (~0.3 s) only where figures are drawn
    out = {}
    n = ident.reg.n
    fits = [("identification", ident.fit_log)]
    if ident.validation is not None:
        fits.append(("validation", ident.validation))
    joints = [j for j in range(n) if j not in ident.prep.held]
    fig = Figure(figsize=(4.2 * len(fits) + 1, 2.0 * len(joints) + 0.8), layout="constrained")
    axs = np.atleast_2d(fig.subplots(len(joints), len(fits), squeeze=False))
    for c, (label, f) in enumerate(fits):
        for r, j in enumerate(joints):
            ax = axs[r, c]
            ax.plot(f.t, f.measured[:, j], ".", ms=2.5, color="0.3", label="measured")
            used = np.isfinite(f.measured[:, j])
            ax.plot(f.t, np.where(used, f.predicted[:, j], np.nan), "-", lw=1, color="C0",
                    label="Y β̂ (rows used)")
            ax.set_ylabel(f"{ident.robot.joint_names[j]} (N m)")
            ax.set_title(f"{label}: RMS {_n(f.rms[j], '.3g')}, R² {_n(f.r2[j], '.4f')}",
                         fontsize=8)
            if r == 0:
                ax.legend(fontsize=7)
        axs[-1, c].set_xlabel("t (s)")
    out["identify_torques.png"] = fig
    fig = Figure(figsize=(2.6 * len(joints) + 0.8, 2.6), layout="constrained")
    axs = np.atleast_1d(fig.subplots(1, len(joints)))
    for ax, j in zip(axs, joints):
        e = ident.est.residual[:, j]
        e = e[np.isfinite(e)]
        ax.hist(e, bins=max(10, min(60, e.size // 10)), color="C0")
        ax.set_xlabel(f"{ident.robot.joint_names[j]} residual (N m)")
        ax.set_title(f"σ = {_n(ident.est.sigma[j], '.3g')} N m", fontsize=8)
    axs[0].set_ylabel("rows")
    out["identify_residuals.png"] = fig
    if motion is not None:
        fig = Figure(figsize=(8, 1.8 * len(joints) + 0.8), layout="constrained")
        axs = np.atleast_1d(fig.subplots(len(joints), 1, sharex=True))
        for ax, j in zip(axs, joints):
            ax.plot(motion.t, motion.q_log[:, j], color="0.3", lw=1.2, label="log")
            ax.plot(motion.t, motion.q_sim[:, j], "--", color="C1", lw=1,
                    label="identified robot, simulated")
            ax.set_ylabel(ident.robot.joint_names[j])
            ax.set_title(f"RMS difference {_n(motion.rms[j], '.3g')}", fontsize=8)
        axs[0].legend(fontsize=7)
        axs[-1].set_xlabel("t (s)")
        out["identify_motion.png"] = fig
    return out


def page(ident, commands: list, files: list, motion=None, notes=()) -> str:
    """The page's HTML (figures as in :func:`figures`, next to it).

    Parameters
    ----------
    ident : Identification
        The identification.
    commands : list of str
        Commands that use the result, listed at the end.
    files : list of str
        The files written, listed at the end.
    motion : Motion, optional
        The simulated comparison, a section of its own.
    notes : sequence of str
        Paragraphs after the summary table (what was not made, and why).

    Returns
    -------
    str
        A whole HTML document, starting with ``SIGNATURE`` (what lets identify
        replace it); every text from the robot, the log and the arguments escaped. It
        refers to the figures by file name: they go in the same folder.
    """
    stamp = _stamp()
    nom = ident.robot
    names = nom.joint_names
    parts = [f"{SIGNATURE}\n<!doctype html><html><head><meta charset='utf-8'>"
             f"<title>twodof identify: {esc(nom.name)}</title><style>{_CSS}</style></head><body>",
             f"<h1>twodof identify: {esc(nom.name)}</h1><p class='stamp'>{esc(stamp)}</p>",
             "<table><tbody>" + "".join(f'<tr><td class="text">{a}</td><td class="text">{b}'
                                        "</td></tr>" for a, b in _summary(ident))
             + "</tbody></table>"]
    for note in notes:
        parts.append(f"<p>{esc(note)}</p>")
    parts += ["<h2>Torques: measured and predicted</h2>",
              "<p>Both through the same filters; the prediction is Y(q̂, q̂', q̂'') β̂ of the "
              "measured motion.</p>", _torque_table(ident),
              '<figure><img src="identify_torques.png" alt="torques"></figure>',
              '<figure><img src="identify_residuals.png" alt="residuals"></figure>']
    if motion is not None:
        parts += ["<h2>The identified robot simulated along the run</h2>",
                  f"<p>{esc(motion.scenario)}, controller {esc(motion.controller)}: "
                  "positions of the identified robot (the engine) beside the log's.</p>",
                  table(["joint", "RMS difference"],
                        [[esc(nm), _n(motion.rms[j], ".3g")] for j, nm in enumerate(names)]),
                  '<figure><img src="identify_motion.png" alt="motion"></figure>']
    meaning = "".join(f"<li><code>{esc(k)}</code> = {esc(v)}</li>"
                      for k, v in ident.reg.meaning.items())
    parts += ["<h2>Base parameters</h2>",
              "<p>The combinations of the standard parameters the torques determine (Gautier "
              "1990), weighted least squares; std from the sandwich covariance (Newey–West, "
              "prewhitened). The consistent robot is the rigid-body robot nearest to them "
              "(log-Cholesky least squares).</p>", _base_table(ident),
              f"<details><summary>standard parameters</summary><ul>{meaning}</ul></details>",
              "<h2>Identified robot</h2>", _robot_table(ident), "<h3>Friction</h3>",
              _friction_table(ident),
              "<h2>Use the result</h2><ul>"
              + "".join(f"<li><code>{esc(c)}</code></li>" for c in commands) + "</ul>",
              "<p>Files: " + ", ".join(f"<code>{esc(f)}</code>" for f in files) + "</p>",
              "</body></html>"]
    return "\n".join(parts)


def _summary(ident) -> list:
    """(what, value) rows, HTML: the description, the log, the filters and decimation, the
    rows used per joint, the joints held, the run's condition number and the time taken."""
    est, nom = ident.est, ident.robot
    names = nom.joint_names
    held = ", ".join(names[j] for j in sorted(ident.prep.held)) or "none"
    return [
        ["robot (description)", esc(f"{nom.name}: {nom.n} joints ({', '.join(names)})")],
        ["log", esc(f"{ident.log.origin}: {ident.log.t.size} samples at "
                    f"{1 / ident.log.T:.6g} Hz, {ident.log.duration:.4g} s")],
        ["position filter", esc(f"{ident.prep.cutoff:.4g} Hz ({ident.prep.cutoff_source}), "
                                f"Butterworth order {ident.options.order}, zero phase")],
        ["decimation", esc(f"every {ident.prep.decimation}th sample, after the same "
                           f"low-pass at {ident.prep.cutoff / 2:.4g} Hz on torque and regressor")],
        ["rows used", esc(", ".join(f"{nm} {int(r)}" for nm, r in zip(names, est.rows)))],
        ["joints held (not moving)", esc(held)],
        ["condition number of the run (column-scaled base regressor)",
         esc(f"{est.deficiency.cond:.4g}")],
        ["time", esc(", ".join(f"{k} {v:.2f} s" for k, v in ident.seconds.items()))],
    ]


def _base_table(ident) -> str:
    """The base parameters: the description's, identified, their std (absolute and %), the
    consistent robot's and its misfit in stds."""
    est, B, fit = ident.est, ident.B, ident.fit
    nominal_beta = ident.beta_nominal
    rows = []
    for k, nm in enumerate(B.names):
        rows.append([f'<span class="text">{esc(nm)}</span>', _n(nominal_beta[k]),
                     _n(est.beta[k]), _n(est.std[k], ".3g"), _n(est.rel_std[k], ".3g"),
                     _n(fit.beta[k]), _n(fit.misfit[k], ".2g")])
    return table(["base parameter", "description", "identified", "std", "std %",
                  "consistent robot", "(robot − identified)/std"], rows)


def _robot_table(ident) -> str:
    """The identified (consistent) robot's parameters beside the description's, with the
    std of each, the others held (or that the torques do not see it)."""
    fit, nom = ident.fit, ident.robot
    prow = []
    for k in fit.params:
        s = fit.sigma_params.get(k, math.nan)
        prow.append([esc(k), _n(float(nom.params[k])), _n(fit.params[k]),
                     _n(s, ".3g") if np.isfinite(s) else "not seen by the torques"])
    return table(["parameter", "description", "identified (consistent)",
                  "std, the others held"], prow)


def _friction_table(ident) -> str:
    """The identified friction per joint: viscous, Coulomb and the torque offset."""
    fit = ident.fit
    frow = [[esc(nm), _n(fit.viscous[j], ".4g"), _n(fit.coulomb[j], ".4g"),
             _n(fit.offset[j], ".4g")] for j, nm in enumerate(ident.robot.joint_names)]
    return table(["joint", "viscous (N m s/rad)", "Coulomb (N m)", "offset (N m)"], frow)


def _torque_table(ident) -> str:
    """Torque RMS error and R² per joint on the identification log (and the validation
    log, if any)."""
    trow = []
    for label, f in [("identification", ident.fit_log), ("validation", ident.validation)]:
        if f is None:
            continue
        for j, nm in enumerate(ident.robot.joint_names):
            trow.append([esc(label), esc(nm), _n(f.rms[j], ".4g"), _n(f.r2[j], ".5f")])
    return table(["log", "joint", "torque RMS error (N m)", "R²"], trow)
