"""A whole arm designed at once: the decoupled joint models of sec. 2.2, one robust
LQR 2DOF controller per joint (3.52)–(3.61), each loop checked, and a PD and a PID
baseline per joint from the same models.

The baselines are placed, not tuned by hand: on the joint model H̄ s² + Ḡ the PD
gives the critically damped pair at ω_c, the magnitude of the slowest closed-loop
pole of the joint's 2DOF design (Kd = 2 H̄ ω_c, Kp = H̄ ω_c² − Ḡ), so that both
controllers aim at the same speed; the PID adds Ki = Kp ω_c / 10, its integral zero a
decade below ω_c (the dissertation's PID gains put it at 0.5 and 0.2 rad/s below
loops of ~10 rad/s, sec. 4.3.2 and Table 4.8).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from . import analysis as A
from . import designer
from .errors import DesignError, WeightError
from .linearize import JointModel
from .pid import PD, PID, baseline_gains

__all__ = ["JointDesign", "RobotDesign", "design_robot"]


@dataclass(frozen=True, eq=False)
class JointDesign:
    """One joint's model, controllers and loop figures.

    Attributes
    ----------
    joint : int
        The joint's index in the robot, 0-based.
    name : str
        The joint's name.
    model : JointModel
        Its decoupled model H̄ s² + Ḡ (2.8), the plant of its designs.
    ctrl : Controller2DOF
        Its robust LQR 2DOF controller (3.52)–(3.61), named by the joint.
    pd, pid : PD, PID
        The baselines placed at `omega_c` (:func:`twodof.pid.baseline_gains`).
    omega_c : float
        rad/s: the magnitude of the slowest closed-loop pole of the 2DOF design.
    loops : dict
        "2dof", "pd", "pid" -> {"stable": bool, "S_inf": ‖S‖∞, "gm": gain margin
        (a factor), "pm": phase margin (deg)} of the nominal loop; an unstable loop has
        S_inf = inf, gm = pm = 0.
    """

    joint: int                 #: 0-based
    name: str
    model: JointModel
    ctrl: object               #: Controller2DOF
    pd: PD
    pid: PID
    omega_c: float             #: rad/s: |slowest closed-loop pole| of the 2DOF design
    loops: dict                #: "2dof", "pd", "pid" -> dict(stable, S_inf, gm, pm)

    def as_dict(self) -> dict:
        """The joint's design as a JSON-ready dict (design-robot's summary.json).

        Returns
        -------
        dict
            ``joint`` (its name), ``model`` (num, den, H_bar, G_bar), ``h``, ``q``,
            ``k``, ``rho``, ``sigma``, ``omega_c`` (rad/s), ``pd`` (Kp, Kd), ``pid``
            (Kp, Ki, Kd) and ``loops``. Infinities stay floats (``inf``).
        """
        return {"joint": self.name, "model": {"num": self.model.num.tolist(),
                                               "den": self.model.den.tolist(),
                                               "H_bar": self.model.H_bar,
                                               "G_bar": self.model.G_bar},
                "h": self.ctrl.h.tolist(), "q": self.ctrl.q.tolist(), "k": self.ctrl.k.tolist(),
                "rho": self.ctrl.data.rho, "sigma": self.ctrl.data.sigma,
                "omega_c": self.omega_c,
                "pd": {"Kp": self.pd.Kp, "Kd": self.pd.Kd},
                "pid": {"Kp": self.pid.Kp, "Ki": self.pid.Ki, "Kd": self.pid.Kd},
                "loops": self.loops}


@dataclass(frozen=True, eq=False)
class RobotDesign:
    """Every free joint's design (locked joints have none).

    Attributes
    ----------
    robot : str
        The robot's name.
    joints : tuple of JointDesign
        One per free joint, in joint order.
    locked : tuple of int
        The locked joints' indices, 0-based, sorted.
    """

    robot: str
    joints: tuple              #: JointDesign per free joint
    locked: tuple = ()

    @property
    def all_stable(self) -> bool:
        """Whether every joint's nominal 2DOF, PD and PID loop is stable."""
        return all(j.loops[c]["stable"] for j in self.joints for c in j.loops)

    def as_dict(self) -> dict:
        """The design as a JSON-ready dict (design-robot's summary.json, before its
        infinities become null).

        Returns
        -------
        dict
            ``robot``, ``locked``, ``all_loops_stable`` and ``joints`` (each
            :meth:`JointDesign.as_dict`).
        """
        return {"robot": self.robot, "locked": list(self.locked),
                "all_loops_stable": self.all_stable,
                "joints": [j.as_dict() for j in self.joints]}


def _loop_figures(lp) -> dict:
    if not lp.stable:
        return {"stable": False, "S_inf": math.inf, "gm": 0.0, "pm": 0.0}
    m = A.margins(lp)
    return {"stable": True, "S_inf": m.S_inf, "gm": m.gm, "pm": m.pm}


def design_robot(robot, rho, sigma, *, reference: str = "step", w0=None, locked=(),
                 models=None, progress=None) -> RobotDesign:
    """Design every free joint of `robot`: its 2DOF controller, a PD and a PID baseline.

    Each joint's model is its decoupled regulation model (2.8) of the nominal
    parameters; its 2DOF controller the robust LQR design (3.52)–(3.61)
    (:func:`twodof.designer.plant`); its baselines placed at ω_c (the module
    docstring); each of the three nominal loops checked for stability, ‖S‖∞ and
    margins. The designs are pure data, to save with
    :func:`twodof.ctrlfile.save_controller`.

    Parameters
    ----------
    robot : RigidRobot
        The robot, with its nominal parameters (the design model).
    rho, sigma : float or array_like, shape (n,)
        Output-error weight (3.44) and observer weight (3.51): one for every joint or
        one per joint.
    reference : {"step", "ramp", "sine"}
        The reference modes every joint tracks with zero error.
    w0 : float or array_like, shape (n,), optional
        The sine references' frequencies, rad/s, one or one per joint; needed for
        "sine", ignored otherwise.
    locked : iterable of int
        Joints held fixed (0-based): no design.
    models : list of JointModel, optional
        The joint models to design on, one per joint (default
        :func:`twodof.designer.models` of `robot`, regulation (2.8)).
    progress : callable(fraction), optional
        Told how the joint models' search goes (:func:`twodof.linearize.joint_models`).

    Returns
    -------
    RobotDesign

    Raises
    ------
    DesignError
        An unknown `reference`, a sine without `w0`, or a joint's design failed (the
        message names the joint).
    WeightError
        `rho` or `sigma` neither one number nor one per joint (DesignError for `w0`).
    PlantError, WeightError
        A joint's model or weight refused by :func:`twodof.design.lqr_2dof`.
    LinearizeError
        The joint models cannot be made (too many joints, a batch of robots).

    References
    ----------
    Bisso (1999), sec. 2.2, (2.8), (3.52)–(3.61), sec. 4.3.2, Table 4.8.
    """
    n = robot.n
    rho = designer.per_joint(rho, n, "rho", WeightError)
    sigma = designer.per_joint(sigma, n, "sigma", WeightError)
    if reference not in ("step", "ramp", "sine"):
        raise DesignError(f"reference must be step, ramp or sine, got {reference!r}")
    if reference == "sine":
        if w0 is None:
            raise DesignError("a sine reference needs w0 (rad/s), one or one per joint")
        w0 = designer.per_joint(w0, n, "w0", DesignError)
    locked = tuple(sorted(set(int(j) for j in locked)))
    models = designer.models(robot, progress=progress) if models is None else models
    out = []
    for j in range(n):
        if j in locked:
            continue
        m = models[j]
        name = robot.joint_names[j]
        try:
            ctrl = designer.plant(m.num, m.den, rho[j], sigma[j], reference=reference,
                                  w0=None if w0 is None else float(w0[j]))
        except DesignError as e:
            raise DesignError(f"joint {name}: {e}") from None
        ctrl = dataclasses.replace(ctrl, name=name[:64])
        wc = float(np.min(np.abs(ctrl.closed_loop_poles)))
        Kp, Ki, Kd = baseline_gains(m.H_bar, m.G_bar, wc)
        pd = PD(Kp, Kd, name=f"PD {name}"[:64])
        pid = PID(Kp, Ki, Kd, name=f"PID {name}"[:64])
        plant = (m.num, m.den)
        loops = {"2dof": _loop_figures(A.loop(ctrl)),
                 "pd": _loop_figures(A.loop(pd, plant=plant)),
                 "pid": _loop_figures(A.loop(pid, plant=plant))}
        out.append(JointDesign(joint=j, name=name, model=m, ctrl=ctrl, pd=pd, pid=pid,
                               omega_c=wc, loops=loops))
    return RobotDesign(robot=robot.name, joints=tuple(out), locked=locked)
