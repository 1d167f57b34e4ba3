"""The general linear controller u = (q r − h y) / k of (3.3): kind "polynomial".

Analog, it is a :class:`~twodof.design.PolynomialController`; digital, any
proper k(z) u = q(z) r − h(z) y, run by the difference equations (B.3) (or
their direct form) of :class:`~twodof.control.digital.Digital2DOF`. The
2DOF kind specializes it; a PD or PID discretized by a method whose result
is not (B.4)/(B.6) is digitally of this kind.
"""

from __future__ import annotations


from ...design import PolynomialController
from ...discrete import _method, polynomial_digital, provenance
from ..digital import Coefficients, Digital2DOF
from .base import ControllerKind, ControllerKindError, DigitalController, per_joint, register

__all__ = ["PolynomialKind"]


def _check_form(form):
    if form not in ("B.3", "direct"):
        raise ControllerKindError(f"form must be 'B.3' or 'direct', got {form!r}")


class PolynomialKind(ControllerKind):
    """The controller kind "polynomial": any u = (q r − h y) / k of (3.3).

    Digital, any proper k(z) u = q(z) r − h(z) y, run by the difference equations (B.3)
    or their direct form (:class:`~twodof.control.digital.Digital2DOF`). Registered on
    import; the 2DOF kind specializes it.

    References
    ----------
    Bisso (1999), (3.3), (B.2)–(B.3).
    """
    name = "polynomial"
    label = "polynomial"
    color = "C4"
    code = 4

    # ---- scenarios: h, q, k for every joint, or one list per joint
    def parse(self, table, n):
        polys = {}
        for key in ("h", "q", "k"):
            v = table.get(key)
            rows = v if isinstance(v, list) and v and all(isinstance(r, list) for r in v) \
                else [v] * n
            if len(rows) != n:
                raise table.error(f"{table.origin}: {table.where} {key}: needs one polynomial "
                                  f"or {n} (one per joint), got {len(rows)}")
            polys[key] = [table.numbers_value(key, r) for r in rows]
        table.done()
        return polys

    def build(self, spec, ctx):
        return per_joint(ctx, lambda j: PolynomialController(
            h=spec["h"][j], q=spec["q"][j], k=spec["k"][j], name=f"{self.label} joint {j + 1}"))

    # ---- digital
    def discretize(self, ctrl, T, method, prewarp=None):
        h, q, k = polynomial_digital(ctrl, T, method, prewarp)
        return DigitalController(h=h, q=q, k=k, T=T, method=_canonical(method), name=ctrl.name,
                                 kind=self.digital_kind, source=provenance(ctrl, prewarp))

    #: the kind of this kind's digital form
    digital_kind = "polynomial"

    def runner(self, dc, umax, form="B.3"):
        _check_form(form)
        r = Digital2DOF(Coefficients.of(dc.h, dc.q, dc.k, dc.T), umax=umax, name=dc.name,
                        form=form)
        r.kind = dc.kind              # logged as what it is, 2dof or polynomial
        return r

    # ---- files
    def file_tables(self, ctrl):
        return {"polynomials": {"h": ctrl.h, "q": ctrl.q, "k": ctrl.k}}

    def from_file(self, tables, name, read):
        p = read(tables.get("polynomials"), "[polynomials]")
        c = PolynomialController(h=p.numbers("h", scalar=False), q=p.numbers("q", scalar=False),
                                 k=p.numbers("k", scalar=False), name=name)
        p.done()
        return c

    # ---- C: (B.3) or the direct form, the arithmetic of Digital2DOF.step
    def c_step(self, P, form):
        _check_form(form)
        U = P.upper()
        if form == "B.3":
            return f"""    int i;
    double w, x, u, us;
    for (i = {U}_ORDER; i > 0; --i) {{
        s->r[i] = s->r[i - 1];
        s->y[i] = s->y[i - 1];
        s->a[i] = s->a[i - 1];
        s->b[i] = s->b[i - 1];
    }}
    s->r[0] = r;
    s->y[0] = y;
    w = Q[0] * s->r[0];
    x = H[0] * s->y[0];
    for (i = 1; i <= {U}_ORDER; ++i) {{
        w += Q[i] * s->r[i] - K[i] * s->a[i];
        x += H[i] * s->y[i] - K[i] * s->b[i];
    }}
    w /= K[0];
    x /= K[0];
    u = w - x;
    us = {P}_sat(s, u);
    s->a[0] = w + (us - u);
    s->b[0] = x;
    s->u = us;
    return us;
"""
        return f"""    int i;
    double acc, u, us;
    for (i = {U}_ORDER; i > 0; --i) {{
        s->r[i] = s->r[i - 1];
        s->y[i] = s->y[i - 1];
        s->a[i] = s->a[i - 1];
    }}
    s->r[0] = r;
    s->y[0] = y;
    acc = Q[0] * s->r[0] - H[0] * s->y[0];
    for (i = 1; i <= {U}_ORDER; ++i) {{
        acc += Q[i] * s->r[i] - H[i] * s->y[i] - K[i] * s->a[i];
    }}
    u = acc / K[0];
    us = {P}_sat(s, u);
    s->a[0] = us;
    s->u = us;
    return us;
"""

    def c_reset(self, P, form):
        _check_form(form)
        U = P.upper()
        if form == "B.3":
            return f"""    /* as Digital2DOF.reset: the ramps constant inputs drive through k(1) = 0 */
    int i;
    double k1 = 0.0, jk = 0.0, qs = 0.0, hs = 0.0, kmax = 0.0, sw, sx;
    for (i = 0; i <= {U}_ORDER; ++i) {{
        k1 += K[i];
        jk += (double)i * K[i];
        qs += Q[i];
        hs += H[i];
        kmax = (K[i] > kmax) ? K[i] : ((-K[i] > kmax) ? -K[i] : kmax);
        s->r[i] = r0;
        s->y[i] = y0;
    }}
    qs *= r0;
    hs *= y0;
    if ((k1 > 0.0 ? k1 : -k1) > 1e-12 * kmax) {{
        for (i = 0; i <= {U}_ORDER; ++i) {{
            s->a[i] = qs / k1;
            s->b[i] = hs / k1;
        }}
    }} else {{
        sw = -qs / jk;
        sx = -hs / jk;
        for (i = 0; i <= {U}_ORDER; ++i) {{
            s->a[i] = u0 - (double)i * sw;
            s->b[i] = -(double)i * sx;
        }}
    }}
    s->u = u0;
"""
        return f"""    int i;
    for (i = 0; i <= {U}_ORDER; ++i) {{
        s->r[i] = r0;
        s->y[i] = y0;
        s->a[i] = u0;
        s->b[i] = 0.0;
    }}
    s->u = u0;
"""

    def c_what(self, form):
        return ("general linear controller, difference equations "
                + ("(B.3)" if form == "B.3" else "k u = q r - h y"))


def _canonical(method):
    return _method(method)


register(PolynomialKind())
