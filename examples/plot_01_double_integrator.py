"""
Table 3.1: the double integrator
================================

The first design of the dissertation (sec. 3.7.1), the double integrator with a step
reference, and its step response.

The plant :math:`1/s^2`, weights :math:`\\rho = 10^{11}` and :math:`\\sigma = 10^4`. The controller
polynomials :math:`h, q, k` of (3.3) come out digit for digit as Table 3.1 prints them;
the closed-loop poles are the roots of :math:`\\bar\\delta_F` (3.55), the observer poles
those of :math:`\\hat q` (3.51).
"""

import matplotlib.pyplot as plt
import numpy as np
from scipy import signal

import twodof

ctrl = twodof.lqr_2dof([1], [1, 0, 0], rho=1e11, sigma=1e4, reference="step")
print("h =", ctrl.h)
print("q =", ctrl.q)
print("k =", ctrl.k)
print("closed-loop poles:", np.round(ctrl.closed_loop_poles, 4))
print("observer poles:   ", np.round(ctrl.observer_poles, 4))

# %%
# The loop transfer functions of (3.7)-(3.12) and the margins of sec. 3.5. The
# supremum of :math:`|S(j\omega)|` is 1.7404; the table's 1.7382 is a grid value.
lp = twodof.loop(ctrl)
m = twodof.margins(lp)
print(f"||S||inf = {lp.S_inf:.5f}")
print(m)

# %%
# Step response of the reference to the output, :math:`T = c\,q / \delta`, and of the
# control effort :math:`u/r`, computed with scipy.signal from the loop's transfer functions.
t = np.linspace(0, 0.15, 1500)
_, y = signal.step(lp.T.to_scipy(), T=t)
_, u = signal.step(lp.U.to_scipy(), T=t)

fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(7, 5), layout="constrained")
ax1.plot(t, y, color="C0", lw=2, label="y (2DOF)")
ax1.axhline(1, color="0.5", lw=0.8)
ax1.set_ylabel("output y")
ax1.legend()
ax1.set_title(r"Step response, $1/s^2$, $\rho = 10^{11}$, $\sigma = 10^4$")
ax2.plot(t, u, color="C3")
ax2.set_ylabel("control u")
ax2.set_xlabel("time t (s)")
ax2.grid(alpha=0.3)
ax1.grid(alpha=0.3)
plt.show()
