"""Hypothesis strategies shared by the tests."""

import numpy as np
from hypothesis import strategies as st


def _roots(draw, count, lo=-6.0, hi=6.0):
    """`count` real roots or conjugate pairs (as a flat list)."""
    out = []
    while len(out) < count:
        if count - len(out) >= 2 and draw(st.booleans()):
            re = draw(st.floats(lo, hi, allow_nan=False))
            im = draw(st.floats(0.2, 6.0))
            out += [complex(re, im), complex(re, -im)]
        else:
            out.append(complex(draw(st.floats(lo, hi, allow_nan=False)), 0.0))
    return out


@st.composite
def coprime_plants(draw, reference="step", w0=1.0):
    """Strictly proper plants c/a of order 1..4, a and c well coprime, c free of zeros
    near the reference modes (else zero-error tracking is impossible) and near the
    imaginary axis (else large weights drive the optimal poles onto it)."""
    n = draw(st.integers(1, 4))
    m = draw(st.integers(0, n - 1))
    poles = _roots(draw, n)
    modes = [0.0] if reference in ("step", "ramp") else [complex(0, w0), complex(0, -w0)]
    for _ in range(50):
        zeros = _roots(draw, m)
        # zeros on the jw axis would let large weights push optimal poles onto it
        ok = all(abs(z - p) > 0.5 for z in zeros for p in poles) and \
            all(abs(z - r) > 0.3 for z in zeros for r in modes) and \
            all(abs(z.real) > 0.2 for z in zeros)
        if ok:
            break
    else:
        zeros = []
    a = draw(st.floats(0.2, 5.0)) * np.real(np.poly(poles))
    c = draw(st.sampled_from([-1.0, 1.0])) * draw(st.floats(0.2, 5.0)) * \
        (np.real(np.poly(zeros)) if zeros else np.ones(1))
    return c, a


log_weights = st.floats(-2.0, 13.0).map(lambda e: 10.0 ** e)
