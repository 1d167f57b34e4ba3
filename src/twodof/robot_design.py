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
from .errors import DesignError
from .linearize import JointModel
from .pid import PD, PID, baseline_gains

__all__ = ["JointDesign", "RobotDesign", "design_robot"]


@dataclass(frozen=True, eq=False)
class JointDesign:
    """One joint's model, controllers and loop figures."""

    joint: int                 #: 0-based
    name: str
    model: JointModel
    ctrl: object               #: Controller2DOF
    pd: PD
    pid: PID
    omega_c: float             #: rad/s: |slowest closed-loop pole| of the 2DOF design
    loops: dict                #: "2dof", "pd", "pid" -> dict(stable, S_inf, gm, pm)

    def as_dict(self) -> dict:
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
    """Every free joint's design (locked joints have none)."""

    robot: str
    joints: tuple              #: JointDesign per free joint
    locked: tuple = ()

    @property
    def all_stable(self) -> bool:
        return all(j.loops[c]["stable"] for j in self.joints for c in j.loops)

    def as_dict(self) -> dict:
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
    """Design every joint of `robot` (the nominal model) with weights `rho`, `sigma`
    (one number or one per joint). Returns a :class:`RobotDesign`; the designs are
    pure data, to save with :func:`twodof.ctrlfile.save_controller`. `progress`
    (callable(fraction)) is told how the joint models' search goes
    (:func:`twodof.linearize.joint_models`)."""
    n = robot.n
    rho = designer.per_joint(rho, n, "rho")
    sigma = designer.per_joint(sigma, n, "sigma")
    if reference not in ("step", "ramp", "sine"):
        raise DesignError(f"reference must be step, ramp or sine, got {reference!r}")
    if reference == "sine":
        if w0 is None:
            raise DesignError("a sine reference needs w0 (rad/s), one or one per joint")
        w0 = designer.per_joint(w0, n, "w0")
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
