"""The PD baseline: kind "pd", Kp + Kd s (sec. 3.7.1, 4.3.2, Table 4.8).

Scenario table: ``Kp`` (N m/rad), ``Kd`` (N m s/rad), one per joint. Its
digital form is (B.4), u(k) = Kp e(k) + Kd (e(k) − e(k−1))/T, which is the
backward difference of Kp + Kd s, stored normalized (k(z) = z). By any other
method of Table B.1 its digital form is not (B.4) and is of kind
"polynomial".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...discrete import pd_b4, polynomial_digital, provenance
from ...errors import DesignError
from ...pid import PD
from ..digital import DigitalPD
from .base import ControllerKind, DigitalController, per_joint, register
from .polynomial import _canonical

__all__ = ["PDKind", "PDSpec"]


@dataclass(frozen=True)
class PDSpec:
    """The ``[controllers.pd]`` table of a scenario.

    Parameters
    ----------
    Kp : ndarray, shape (n,)
        Proportional gains, N m/rad (N/m).
    Kd : ndarray, shape (n,)
        Derivative gains, N m s/rad (N s/m).
    """
    Kp: np.ndarray
    Kd: np.ndarray


def _normalized(h, q, k, order, what):
    """(h, q, k) divided by k's leading coefficient, checked to be a 1DOF law (q = h) of
    the given order."""
    if k.size != order + 1 or k[0] == 0:
        raise DesignError(f"a digital {what} has k(z) of degree {order}, got {k.size - 1}")
    lead = k[0]
    h, q, k = (np.concatenate([np.zeros(order + 1 - p.size), p]) / lead for p in (h, q, k))
    if not np.array_equal(h, q):
        raise DesignError(f"a digital {what} acts on the error (q(z) = h(z)); these "
                          "coefficients have q != h")
    return h, q, k


class PDKind(ControllerKind):
    """The controller kind "pd": the PD baseline Kp + Kd s (sec. 3.7.1, 4.3.2, Table 4.8).

    Its digital form is (B.4) whatever the scenario's method; the module docstring says
    the rest. Registered on import.

    References
    ----------
    Bisso (1999), sec. 3.7.1, 4.3.2, (B.4), Table 4.8.
    """
    name = "pd"
    label = "PD"
    color = "C3"
    code = 1
    c_arrays = ("H",)

    def parse(self, table, n):
        spec = PDSpec(Kp=table.numbers("Kp", n, nonneg=True),
                      Kd=table.numbers("Kd", n, nonneg=True))
        table.done()
        return spec

    def build(self, spec, ctx):
        return per_joint(ctx, lambda j: PD(spec.Kp[j], spec.Kd[j], name=f"PD joint {j + 1}"))

    def discretize(self, ctrl, T, method, prewarp=None):
        if _canonical(method) == "backward" and prewarp is None:
            return self.sampled(ctrl, T, method)
        h, q, k = polynomial_digital(ctrl, T, method, prewarp)
        return DigitalController(h=h, q=q, k=k, T=T, method=_canonical(method), name=ctrl.name,
                                 kind="polynomial", source=provenance(ctrl, prewarp))

    def sampled(self, ctrl, T, method):
        """(B.4), whatever the scenario's method.

        Parameters
        ----------
        ctrl : PD
            The analog PD.
        T : float
            Sampling period, s.
        method : str
            The scenario's method, not used: a PD runs (B.4).

        Returns
        -------
        DigitalController
            Kind "pd", method "backward".
        """
        h, q, k = pd_b4(ctrl.Kp, ctrl.Kd, T)
        return DigitalController(h=h, q=q, k=k, T=T, method="backward", name=ctrl.name,
                                 kind="pd", source=provenance(ctrl))

    def check_digital(self, h, q, k):
        h, q, k = _normalized(h, q, k, 1, "PD (B.4)")
        if k[1] != 0:
            raise DesignError(f"a digital PD (B.4) has k(z) = z, got k = {k.tolist()}")
        return h, q, k

    def runner(self, dc, umax, form="B.3"):
        h0, h1 = dc.h
        return DigitalPD(h0 + h1, -h1 * dc.T, dc.T, umax=umax, name=dc.name)

    def file_tables(self, ctrl):
        return {"gains": {"Kp": ctrl.Kp, "Kd": ctrl.Kd},
                "polynomials": {"h": ctrl.h, "q": ctrl.q, "k": ctrl.k}}

    def from_file(self, tables, name, read):
        g = read(tables.get("gains"), "[gains]")
        c = PD(g.number("Kp", positive=True), g.number("Kd", nonneg=True), name=name)
        g.done()
        _same_polynomials(c, tables, read)
        return c

    def c_step(self, P, form):
        return f"""    /* (B.4): H = [Kp + Kd/T, -Kd/T] on the error */
    double e = r - y;
    double u = H[0] * e + H[1] * (s->r[0] - s->y[0]);
    s->r[0] = r;
    s->y[0] = y;
    s->u = {P}_sat(s, u);
    return s->u;
"""

    def c_reset(self, P, form):
        return """    s->r[0] = r0;
    s->y[0] = y0;
    s->u = u0;
"""

    def c_what(self, form):
        return "PD controller (B.4)"


def _same_polynomials(c, tables, read):
    """The [polynomials] of a PD/PID file must be those its [gains] give."""
    p = read(tables.get("polynomials"), "[polynomials]")
    for key in ("h", "q", "k"):
        if not np.array_equal(getattr(c, key), p.numbers(key, scalar=False)):
            raise DesignError(f"[polynomials] {key} does not follow from the [gains]")
    p.done()


register(PDKind())
