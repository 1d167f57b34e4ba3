"""Joint friction: viscous, Coulomb, Stribeck and stiction that actually sticks.

Per joint i, with v its speed (rad/s or m/s; the motor side of a flexible joint) and
τ_a the torque that would accelerate it without friction (u − T_d − C q' − G for a rigid
joint, u − T_d − K (q_M − q) for a rotor):

    |v| ≥ v_b:  F = sign(v) (F_c + (F_s − F_c) exp(−(v/v_s)²)) + f_v v
                (Stribeck curve: static level F_s at rest, falling to the Coulomb level
                F_c with the Stribeck speed v_s, plus viscous f_v [ADC94, eq. (2)])
    |v| < v_b:  F = clip(τ_a, −F_s, F_s)
                (Karnopp's zero-velocity band v_b [Kar85]: inside it friction balances
                the applied torque up to the breakaway level F_s)

and the equation of motion gets −F on the joint. Karnopp's band alone lets a joint creep
at the speed it entered with; so after every integration step a joint whose speed is in
the band or changed sign during the step, with |τ_a| ≤ F_s, is stuck: its speed is set
to zero. That removes kinetic energy only (friction never creates it), keeps a joint
below breakaway exactly at rest for as long as it stays below (to numerical zero, with
the other joints' coupling through H(q) the only way to move it), and needs no smaller
step than the run without friction: the stick test replaces the stiff bristle dynamics
of a LuGre model [CDW95], which would need a step near 1e-5 s at these stiffnesses.

A scenario's ``[friction]`` table gives the fields of :class:`Friction` by name
(``viscous``, ``coulomb``, ``static``, ``stribeck``, ``band``; each one number for every
joint or one per joint) and an optional ``source`` string; in Python,
``friction=Friction(...)`` of :func:`twodof.sim.engine.simulate_system` and of
:class:`twodof.runtime.hardware.SimulatedRobot`.

[Kar85] D. Karnopp, Computer simulation of stick-slip friction in mechanical dynamic
systems, ASME J. Dyn. Syst. Meas. Control 107(1), 100-103, 1985.
[ADC94] B. Armstrong-Hélouvry, P. Dupont, C. Canudas de Wit, A survey of models, analysis
tools and compensation methods for the control of machines with friction, Automatica
30(7), 1083-1138, 1994.
[CDW95] C. Canudas de Wit, H. Olsson, K. J. Åström, P. Lischinsky, A new model for
control of systems with friction, IEEE Trans. Autom. Control 40(3), 419-425, 1995.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import TwoDOFError

__all__ = ["Friction", "FrictionError", "COLUMNS"]

#: the columns of the engine's friction rows (nb, n, 5)
COLUMNS = ("viscous", "coulomb", "static", "stribeck", "band")
#: default Karnopp band (rad/s or m/s)
BAND = 1e-3
#: default Stribeck speed (rad/s or m/s), used where static > coulomb
STRIBECK = 0.01


class FrictionError(TwoDOFError, ValueError):
    """Friction parameters that make no physical sense."""


@dataclass(frozen=True, eq=False)
class Friction:
    """Per-joint friction (N m s/rad, N m, N m, rad/s, rad/s; N and m for prismatic
    joints): arrays of n values, or (B, n) for a batch. Static defaults to Coulomb (no
    Stribeck peak); see the module docstring for the model.

    The values are checked when the engine or the simulated hardware takes them
    (:meth:`rows`), not here: a :class:`FrictionError`, which the engine reports as a
    :class:`twodof.sim.engine.SimulationError`, the simulated hardware as a
    :class:`twodof.runtime.hardware.HardwareError` and a scenario file as a
    :class:`twodof.sim.scenario_spec.ScenarioError`.

    Attributes
    ----------
    viscous : float or array_like
        f_v, N m s/rad (N s/m for a prismatic joint), ≥ 0. Default 0.
    coulomb : float or array_like
        The sliding level F_c, N m (N), ≥ 0. Default 0.
    static : float or array_like or None
        The breakaway level F_s, N m (N), ≥ `coulomb`; None: equal to `coulomb` (no
        Stribeck peak). Default None.
    stribeck : float or array_like
        The Stribeck speed v_s, rad/s (m/s), > 0. Default :data:`STRIBECK`, 0.01.
    band : float or array_like
        Karnopp's zero-velocity band v_b, rad/s (m/s), > 0. Default :data:`BAND`, 1e-3.

    References
    ----------
    Armstrong-Hélouvry, Dupont and Canudas de Wit (1994), eq. (2) (the Stribeck curve);
    Karnopp (1985) (the zero-velocity band); see the module docstring.
    """

    viscous: object = 0.0
    coulomb: object = 0.0
    static: object = None
    stribeck: object = STRIBECK
    band: object = BAND

    def rows(self, nb: int, n: int) -> np.ndarray:
        """The engine's (nb, n, 5) rows, checked: every value finite, none negative,
        static ≥ coulomb, Stribeck speed and band > 0.

        Parameters
        ----------
        nb : int
            Batch members (variants); 1 for one robot.
        n : int
            Joints.

        Returns
        -------
        ndarray, shape (nb, n, 5)
            Columns :data:`COLUMNS`: viscous (N m s/rad), coulomb, static (N m), stribeck,
            band (rad/s); N and m for a prismatic joint. C-contiguous.

        Raises
        ------
        FrictionError
            A field that is not one value, n values (per joint) or (nb, n) (per variant
            and joint); a value not finite or negative; a Stribeck speed or band of 0;
            static below coulomb.
        """
        cols = []
        for name in COLUMNS:
            v = getattr(self, name)
            if name == "static" and v is None:
                v = self.coulomb
            try:
                a = np.broadcast_to(np.asarray(v, float), (nb, n))
            except ValueError:
                raise FrictionError(f"friction {name}: needs one value per joint ({n}) or "
                                    f"per variant and joint, got shape "
                                    f"{np.shape(v)}") from None
            if not np.all(np.isfinite(a)):
                raise FrictionError(f"friction {name} must be finite, got {np.asarray(v).tolist()!r}")
            if np.any(a < 0):
                raise FrictionError(f"friction {name} must be >= 0, got {np.asarray(v).tolist()!r}")
            if name in ("stribeck", "band") and np.any(a <= 0):
                raise FrictionError(f"friction {name} must be > 0, got {np.asarray(v).tolist()!r}")
            cols.append(a)
        out = np.ascontiguousarray(np.stack(cols, axis=-1))
        if np.any(out[..., 2] < out[..., 1]):
            raise FrictionError("friction static must be >= coulomb (the breakaway level is "
                                "at least the sliding one)")
        return out

    @property
    def active(self) -> bool:
        """Whether any viscous, Coulomb or static value is nonzero (else no friction)."""
        return any(np.any(np.asarray(getattr(self, k) if getattr(self, k) is not None
                                     else 0.0, float) != 0) for k in
                   ("viscous", "coulomb", "static"))


def no_friction(nb: int, n: int) -> np.ndarray:
    """Rows of a frictionless plant (the engine's default).

    Parameters
    ----------
    nb : int
        Batch members.
    n : int
        Joints.

    Returns
    -------
    ndarray, shape (nb, n, 5)
        Zero viscous, Coulomb and static levels, the default Stribeck speed and band
        (:data:`STRIBECK`, :data:`BAND`), in the columns of :data:`COLUMNS`.
    """
    out = np.zeros((nb, n, 5))
    out[..., 3] = STRIBECK
    out[..., 4] = BAND
    return out
