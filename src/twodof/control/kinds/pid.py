"""The PID baseline: kind "pid", Kp + Ki/s + Kd s, or with the derivative
filter of (B.5) (sec. 3.7.1, 4.3.2, Table 4.8, appendix C).

Scenario table: ``Kp``, ``Ki``, ``Kd`` (one per joint) and ``N`` (the
derivative filter of (B.5); none: ideal). Its digital form is (B.6)–(B.8)
(forward difference on the integral, backward on the filtered derivative),
method "B.6", with N = 3 (appendix C) when the table gives none; by a method
of Table B.1 its digital form is of kind "polynomial".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...discrete import pid_b6, polynomial_digital, provenance
from ...pid import PID
from ..digital import Coefficients, DigitalPID
from .base import ControllerKind, DigitalController, per_joint, register
from .pd import _normalized, _same_polynomials
from .polynomial import _canonical

__all__ = ["PIDKind", "PIDSpec", "N_DEFAULT"]

#: the derivative filter of appendix C, used for (B.6) when a PID has none
N_DEFAULT = 3.0


@dataclass(frozen=True)
class PIDSpec:
    """The ``[controllers.pid]`` table of a scenario.

    Parameters
    ----------
    Kp : ndarray, shape (n,)
        Proportional gains, N m/rad.
    Ki : ndarray, shape (n,)
        Integral gains, N m/(rad s).
    Kd : ndarray, shape (n,)
        Derivative gains, N m s/rad.
    N : float, optional
        Derivative filter ratio of (B.5); None: ideal (its digital form takes N = 3,
        appendix C).
    """
    Kp: np.ndarray
    Ki: np.ndarray
    Kd: np.ndarray
    N: float | None = None


class PIDKind(ControllerKind):
    """The controller kind "pid": Kp + Ki/s + Kd s, or with the filter of (B.5).

    Its digital form is (B.6)–(B.8), method "B.6"; the module docstring says the rest.
    Registered on import.

    References
    ----------
    Bisso (1999), sec. 3.7.1, 4.3.2, (B.5)–(B.8), Table 4.8, appendix C.
    """
    name = "pid"
    label = "PID"
    color = "C2"
    code = 2
    c_arrays = ("H", "K")

    def parse(self, table, n):
        spec = PIDSpec(Kp=table.numbers("Kp", n, nonneg=True),
                       Ki=table.numbers("Ki", n, nonneg=True),
                       Kd=table.numbers("Kd", n, nonneg=True),
                       N=table.number("N", None, positive=True))
        table.done()
        return spec

    def build(self, spec, ctx):
        return per_joint(ctx, lambda j: PID(spec.Kp[j], spec.Ki[j], spec.Kd[j], N=spec.N,
                                            name=f"PID joint {j + 1}"))

    def discretize(self, ctrl, T, method, prewarp=None):
        if method == "B.6" and prewarp is None:
            return self.sampled(ctrl, T, method)
        h, q, k = polynomial_digital(ctrl, T, method, prewarp)
        return DigitalController(h=h, q=q, k=k, T=T, method=_canonical(method), name=ctrl.name,
                                 kind="polynomial", source=provenance(ctrl, prewarp))

    def sampled(self, ctrl, T, method):
        """(B.6), whatever the scenario's method.

        Parameters
        ----------
        ctrl : PID
            The analog PID (an ideal one gets N = 3, appendix C).
        T : float
            Sampling period, s.
        method : str
            The scenario's method, not used: a PID runs (B.6).

        Returns
        -------
        DigitalController
            Kind "pid", method "B.6".
        """
        N = N_DEFAULT if ctrl.N is None else ctrl.N
        h, q, k = pid_b6(ctrl.Kp, ctrl.Ki, ctrl.Kd, N, T)
        return DigitalController(h=h, q=q, k=k, T=T, method="B.6", name=ctrl.name,
                                 kind="pid", source=provenance(ctrl))

    def check_digital(self, h, q, k):
        return _normalized(h, q, k, 2, "PID (B.6)")

    def runner(self, dc, umax, form="B.3"):
        return DigitalPID.from_coefficients(Coefficients.of(dc.h, dc.q, dc.k, dc.T), umax,
                                            dc.name)

    def file_tables(self, ctrl):
        return {"gains": {"Kp": ctrl.Kp, "Ki": ctrl.Ki, "Kd": ctrl.Kd, "N": ctrl.N},
                "polynomials": {"h": ctrl.h, "q": ctrl.q, "k": ctrl.k}}

    def from_file(self, tables, name, read):
        g = read(tables.get("gains"), "[gains]")
        c = PID(g.number("Kp", positive=True), g.number("Ki", nonneg=True),
                g.number("Kd", nonneg=True), N=g.number("N", None, positive=True), name=name)
        g.done()
        _same_polynomials(c, tables, read)
        return c

    def c_step(self, P, form):
        return f"""    /* (B.6): u(k) = -a4 u(k-1) - a5 u(k-2) + a1 e(k) + a2 e(k-1) + a3 e(k-2) */
    double u, us;
    s->r[2] = s->r[1];
    s->r[1] = s->r[0];
    s->r[0] = r - y;
    u = -K[1] * s->a[0] - K[2] * s->a[1] + H[0] * s->r[0] + H[1] * s->r[1] + H[2] * s->r[2];
    us = {P}_sat(s, u);
    s->a[1] = s->a[0];
    s->a[0] = us;
    s->u = us;
    return us;
"""

    def c_reset(self, P, form):
        return """    double e0 = r0 - y0;
    s->r[0] = e0;
    s->r[1] = e0;
    s->r[2] = e0;
    s->a[0] = u0;
    s->a[1] = u0;
    s->a[2] = 0.0;
    s->u = u0;
"""

    def c_what(self, form):
        return "PID controller with filtered derivative (B.6)"


register(PIDKind())
