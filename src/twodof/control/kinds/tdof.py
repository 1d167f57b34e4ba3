"""The robust LQR 2DOF controller of chapter 3: kind "2dof".

Scenario table ``[controllers.<entry>]`` (kind = "2dof", the default for an
entry called 2dof): ``rho``, ``sigma`` (one per joint or one for all),
``reference`` ("step", "ramp", "sine"; sine uses the reference's ω of the
joint), ``poles`` ("extended" (3.55) or "separate" (3.56)), ``delta_r``,
``a_bar`` ("product" or "lcm"). Each free joint gets
:func:`~twodof.design.lqr_2dof` on its design model (the scenario's
``[design]``). Digitally it is the general difference equation of
:mod:`.polynomial` (Table 4.7 is its Tustin form); its controller file keeps
the plant and the whole design (3.52)–(3.61).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ... import poly
from ... import designer
from ...design import Controller2DOF, DesignData
from ...discrete import loop_is_stable, polynomial_digital, provenance
from ...errors import DesignError
from .base import DigitalController, per_joint, register
from .polynomial import PolynomialKind, _canonical

__all__ = ["TwoDOFKind", "TwoDOFSpec"]

#: the intermediate polynomials of a design, as its controller file keeps them
DESIGN_ARRAYS = ("p_r", "p_r_bar", "a_bar", "delta_F_bar", "q_hat", "k_bar", "q_bar", "h_hat",
                 "delta", "delta_r")
REFERENCES = ("step", "ramp", "sine")


@dataclass(frozen=True)
class TwoDOFSpec:
    """Weights and design options of a scenario's 2DOF controllers (per joint).

    The ``[controllers.2dof]`` table of a scenario, parsed.

    Attributes
    ----------
    rho : ndarray, shape (n,)
        Output-error weights ρ > 0 of (3.44), one per joint.
    sigma : ndarray, shape (n,)
        Observer weights σ > 0 of (3.51), one per joint.
    reference : tuple of str, shape (n,)
        Per joint the reference modes tracked with zero error: "step", "ramp" or
        "sine" (the scenario's sine reference's ω of that joint).
    poles : {"extended", "separate"}
        δ̄F from the extended factorization (3.55), or δF·δ_r (3.56).
    delta_r : ndarray, optional
        δ_r(s) for "separate", highest power first.
    a_bar : {"product", "lcm"}
        ā = a·p_r, or the least common multiple of a and p_r (3.53).
    """

    rho: np.ndarray
    sigma: np.ndarray
    reference: tuple
    poles: str = "extended"
    delta_r: np.ndarray | None = None
    a_bar: str = "product"


class TwoDOFKind(PolynomialKind):
    """The controller kind "2dof": the robust LQR 2DOF controller (3.52)–(3.61).

    Each free joint gets :func:`twodof.designer.plant` (:func:`~twodof.design.lqr_2dof`)
    on its design model; its digital form is the polynomial kind's difference equation
    (B.3), refused when its sampled-data loop with a ZOH does not stabilize the design
    plant; its controller file keeps the plant and the whole design, and loading one
    checks the identity a k + c h = δ̄F q̂ (3.5), (3.57). Registered on import; the module
    docstring says the rest.

    References
    ----------
    Bisso (1999), sec. 3.6.3, (3.52)–(3.61), Table 4.7; Wolovich (1995).
    """
    name = "2dof"
    label = "2DOF"
    color = "C0"
    code = 3
    digital_kind = "2dof"

    def parse(self, table, n):
        spec = TwoDOFSpec(rho=table.numbers("rho", n, positive=True),
                          sigma=table.numbers("sigma", n, positive=True),
                          reference=tuple(table.strings("reference", n, "step",
                                                        choices=REFERENCES)),
                          poles=table.string("poles", "extended",
                                             choices=("extended", "separate")),
                          delta_r=table.numbers("delta_r", default=None),
                          a_bar=table.string("a_bar", "product", choices=("product", "lcm")))
        table.done()
        return spec

    def build(self, spec, ctx):
        plants = ctx.plants()

        def make(j):
            ref = spec.reference[j]
            w0 = ctx.reference_frequency(j) if ref == "sine" else None
            return designer.plant(*plants[j], spec.rho[j], spec.sigma[j], reference=ref, w0=w0,
                                  poles=spec.poles, delta_r=None if spec.delta_r is None else
                                  tuple(spec.delta_r.tolist()), a_bar=spec.a_bar)
        return per_joint(ctx, make)

    def discretize(self, ctrl, T, method, prewarp=None):
        h, q, k = polynomial_digital(ctrl, T, method, prewarp)
        dc = DigitalController(h=h, q=q, k=k, T=T, method=_canonical(method), name=ctrl.name,
                               kind=self.digital_kind, source=provenance(ctrl, prewarp))
        if getattr(ctrl, "num", None) is not None and not loop_is_stable(dc, ctrl.num, ctrl.den):
            raise DesignError(f"the {_canonical(method)} controller at T = {T:g} s does not "
                              "stabilize its design plant (sampled-data loop with ZOH): "
                              "sample faster or use another method")
        return dc

    # ---- files: the plant, the design and its intermediate polynomials
    def file_tables(self, ctrl):
        d = ctrl.data
        design = {"method": d.method, "rho": d.rho, "sigma": d.sigma, "reference": d.reference,
                  "w0": d.w0, "poles": d.poles, "a_bar": d.a_bar_method, "h_hat": d.h_hat_choice,
                  "polynomials": {k: getattr(d, k) for k in DESIGN_ARRAYS}}
        if d.residuals:
            design["residuals"] = dict(d.residuals)
        return {"plant": {"num": ctrl.num, "den": ctrl.den}, "design": design,
                "polynomials": {"h": ctrl.h, "q": ctrl.q, "k": ctrl.k}}

    def from_file(self, tables, name, read):
        pol = read(tables.get("polynomials"), "[polynomials]")
        polys = {k: pol.numbers(k, scalar=False) for k in ("h", "q", "k")}
        pol.done()
        plant = read(tables.get("plant"), "[plant]")
        num, den = plant.numbers("num", scalar=False), plant.numbers("den", scalar=False)
        plant.done()
        des = read(tables.get("design"), "[design]")
        dp = read(des.get("polynomials"), "[design.polynomials]")
        arrays = {k: dp.numbers(k, **({"default": None} if k == "delta_r" else {}), scalar=False)
                  for k in DESIGN_ARRAYS}
        dp.done()
        res = read(des.get("residuals", {}), "[design.residuals]")
        residuals = {k: res.number(k, nonneg=True) for k in list(res.t)}
        res.done()
        data = DesignData(method=des.string("method", choices=("lqr", "placement",
                                                               "robust-placement")),
                          rho=des.number("rho", None, positive=True),
                          sigma=des.number("sigma", None, positive=True),
                          reference=des.string("reference", choices=(*REFERENCES, "custom",
                                                                     "none")),
                          poles=des.string("poles", choices=("extended", "separate", "placed")),
                          a_bar_method=des.string("a_bar", choices=("product", "lcm")),
                          h_hat_choice=des.string("h_hat", choices=("monic", "minimal", "-")),
                          w0=des.number("w0", None, positive=True), residuals=residuals,
                          **arrays)
        des.done()
        ctrl = Controller2DOF(h=polys["h"], q=polys["q"], k=polys["k"], name=name, num=num,
                              den=den, closed_loop_poles=poly.roots(arrays["delta_F_bar"]),
                              observer_poles=poly.roots(arrays["q_hat"]), data=data)
        _check_design(ctrl)
        return ctrl

    def c_what(self, form):
        return "2DOF controller, difference equations " + ("(B.3)" if form == "B.3" else
                                                           "k u = q r - h y")


def _check_design(c):
    """A loaded design must satisfy its own identities: a k + c h = δ (3.5), and δ = δ̄F q̂."""
    d = c.data
    lhs = poly.add(poly.mul(c.den, c.k), poly.mul(c.num, c.h))
    if poly.relative_residual(lhs, d.delta) > 1e-8 or \
            poly.relative_residual(poly.mul(d.delta_F_bar, d.q_hat), d.delta) > 1e-8:
        raise DesignError("the polynomials do not satisfy the design identity a k + c h = "
                          "delta_F_bar q_hat (3.5)")


register(TwoDOFKind())
