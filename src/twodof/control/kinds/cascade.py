"""The cascades on inverse dynamics of chapter 5, (5.8)–(5.15), for
flexible-joint robots: kinds "cascade-2dof" and "cascade-pd".

Scenario tables. cascade-2dof: ``rigid_rho``, ``rigid_sigma`` (link stage),
``rotor_rho``, ``rotor_sigma`` (rotor stage), ``poles`` ("separate" (3.56),
the default, or "extended" (3.55)), ``delta_r`` (default s + 10).
cascade-pd: ``rigid_w``, ``rotor_w`` (Kp = w², Kd = 2 w per stage, sec.
5.3.3). Both stages are designed on 1/s² (5.12), (5.15); the linearizing
maps use the scenario's design model. The cascade runs analog only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..cascade import cascade_2dof, cascade_pd
from .base import ControllerKind, register

__all__ = ["Cascade2DOFKind", "CascadePDKind"]


@dataclass(frozen=True)
class Cascade2DOFSpec:
    """The ``[controllers.<entry>]`` table of kind "cascade-2dof".

    Parameters
    ----------
    rigid_rho, rigid_sigma : float
        ρ and σ of the link stage (5.12).
    rotor_rho, rotor_sigma : float
        ρ and σ of the rotor stage (5.15).
    poles : {"separate", "extended"}
        (3.56) (the default) or (3.55), both stages.
    delta_r : tuple of float
        δ_r of (3.56), highest power first; default s + 10.
    """
    rigid_rho: float
    rigid_sigma: float
    rotor_rho: float
    rotor_sigma: float
    poles: str = "separate"
    delta_r: tuple = (1.0, 10.0)


@dataclass(frozen=True)
class CascadePDSpec:
    """The ``[controllers.<entry>]`` table of kind "cascade-pd".

    Parameters
    ----------
    rigid_w, rotor_w : float
        Each stage's bandwidth w, rad/s: Kp = w², Kd = 2 w (sec. 5.3.3).
    """
    rigid_w: float
    rotor_w: float


class Cascade2DOFKind(ControllerKind):
    """The controller kind "cascade-2dof": the cascade of chapter 5 with 2DOF stages.

    Controls flexible robots only; one controller object for the whole robot, analog.

    References
    ----------
    Bisso (1999), ch. 5, (5.8)–(5.15); Spong (1987) for the model.
    """
    name = "cascade-2dof"
    label = "2DOF cascade"
    color = "C0"
    code = 5
    per_joint = False
    robots = "flexible"

    def parse(self, table, n):
        spec = Cascade2DOFSpec(
            rigid_rho=table.number("rigid_rho", positive=True),
            rigid_sigma=table.number("rigid_sigma", positive=True),
            rotor_rho=table.number("rotor_rho", positive=True),
            rotor_sigma=table.number("rotor_sigma", positive=True),
            poles=table.string("poles", "separate", choices=("extended", "separate")),
            delta_r=tuple(table.numbers("delta_r", 2, default=np.array([1.0, 10.0])).tolist()))
        table.done()
        return spec

    def build(self, spec, ctx):
        return ctx.design(cascade_2dof, ctx.design_robot(), spec.rigid_rho, spec.rigid_sigma,
                          spec.rotor_rho, spec.rotor_sigma, poles=spec.poles,
                          delta_r=spec.delta_r)


class CascadePDKind(ControllerKind):
    """The controller kind "cascade-pd": the cascade of chapter 5 with PD stages.

    References
    ----------
    Bisso (1999), sec. 5.3.3.
    """
    name = "cascade-pd"
    label = "PD cascade"
    color = "C3"
    code = 6
    per_joint = False
    robots = "flexible"

    def parse(self, table, n):
        spec = CascadePDSpec(rigid_w=table.number("rigid_w", positive=True),
                             rotor_w=table.number("rotor_w", positive=True))
        table.done()
        return spec

    def build(self, spec, ctx):
        return cascade_pd(ctx.design_robot(), spec.rigid_w, spec.rotor_w)


register(Cascade2DOFKind())
register(CascadePDKind())
