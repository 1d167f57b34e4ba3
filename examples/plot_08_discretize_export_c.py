"""
Discretize a design and export it as C
======================================

Table 4.6's joint-1 controller, made digital by Tustin at T = 1 ms (Table B.1): the
coefficients are Table 4.7's, digit for digit. The digital controller's step response
against the analog loop's, then the C99 code (no allocation, the same arithmetic in the
same order as the Python ``step``) written to a folder.
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from scipy import signal

import twodof
from twodof.control.digitize import from_digital
from twodof.export import export_c

ctrl = twodof.lqr_2dof([1], [4.2358756, 0, 0], rho=1e11, sigma=1e4)
dc = twodof.discretize(ctrl, T=0.001, method="tustin")
print("h(z) =", dc.h)
print("q(z) =", dc.q)
print("k(z) =", dc.k)

# %%
# The running controller, one ``step(r, y)`` per sample, closed around the joint
# 1/(H s^2), H = 4.2358756 kg m^2, whose motion over one period with the torque held
# (zero-order hold) is exact: q += T qd + T^2 u / (2 H), qd += T u / H.
T, H = dc.T, 4.2358756
run = from_digital(dc)
q = qd = 0.0
N = 400
y_dig = np.zeros(N)
for k in range(N):
    u = run.step(1.0, q)
    y_dig[k] = q
    q, qd = q + T * qd + T * T * u / (2 * H), qd + T * u / H

t = np.arange(N) * T
lp = twodof.loop(ctrl)
_, y_an = signal.step(lp.T.to_scipy(), T=t)
fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
ax.plot(t, y_an, color="C0", lw=2, label="analog loop")
ax.step(t, y_dig, where="post", color="C3", lw=1, label="digital, Tustin 1 ms")
ax.set_xlabel("time t (s)")
ax.set_ylabel("output y (rad)")
ax.set_title("Table 4.7: the joint-1 controller at T = 1 ms")
ax.grid(alpha=0.3)
ax.legend()
# the hold delays the loop by about T/2: the largest difference is near the steepest
# part of the response, about its slope times T/2
print("largest difference to the analog step response:", f"{np.max(np.abs(y_dig - y_an)):.2e}")
print("the analog slope's maximum times T/2:", f"{np.max(np.gradient(y_an, t)) * T / 2:.2e}")

# %%
# The C code: a header and a source file, ``gcc -std=c99 -Wall -Wextra -Werror`` clean.
out = Path(tempfile.mkdtemp())
header, source = export_c(dc, out, prefix="joint1")
print(header.read_text())
plt.show()
