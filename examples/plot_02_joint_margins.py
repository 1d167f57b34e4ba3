"""
S, T and the margins of a robot joint
=====================================

The sensitivity, the complementary sensitivity and the margins of Table 4.6's design
for joint 1 of the SCARA.

The linear model :math:`\\bar H_{11} s^2`
(2.8) is derived from the robot's nominal parameters (Table A.2), not typed in. The
loop's :math:`|S|`, :math:`|T|` and :math:`|L|` show what the robustness conditions of
sec. 3.5 ask: :math:`\\|S\\|_\\infty` bounds the gain and phase margins (3.18), and the
disturbance weight :math:`|W_s|` (3.30) must lie below :math:`|L|` at low frequency.
"""

import matplotlib.pyplot as plt
import numpy as np

import twodof
from twodof import analysis, robots
from twodof.linearize import joint_models

scara = robots.load("scara4", "nominal")
model = joint_models(scara)[0]                  # joint 1: H11 s^2, gravity acts on d3 only
print("joint 1 model: num =", model.num, " den =", model.den)

ctrl = twodof.lqr_2dof(model.num, model.den, rho=1e11, sigma=1e4)
lp = analysis.loop(ctrl, name="2DOF")
m = analysis.margins(lp)
print(f"||S||inf = {m.S_inf:.4f} at {m.w_S:.1f} rad/s")
print(f"phase margin {m.pm:.1f} deg (bound from ||S||inf: {m.pm_bound:.1f} deg)")
print(f"lower gain margin {m.gm_lower:.3f} (bound {m.gm_lower_bound:.3f})")

# %%
# The loop condition (3.30) for an input step disturbance of 10 N m: the intervals where
# it fails are returned, empty when it holds everywhere on the grid.
W_s = analysis.disturbance_weight(model.num, model.den, amplitude=10.0)
check = analysis.check_disturbance(lp, W_s)
print(check)

omega = np.logspace(-2, 4, 1500)
db = lambda x: 20 * np.log10(np.abs(x))
fig, ax = plt.subplots(figsize=(7, 4.5), layout="constrained")
ax.semilogx(omega, db(lp.S.freqresp(omega)), label="|S|", color="C1")
ax.semilogx(omega, db(lp.T.freqresp(omega)), label="|T|", color="C0")
ax.semilogx(omega, db(lp.L.freqresp(omega)), label="|L|", color="C2")
ax.semilogx(omega, db(W_s.freqresp(omega)), ":", color="k", label="|W_s| (3.30)")
ax.axhline(db(m.S_inf), color="C1", ls="--", lw=0.8)
ax.annotate(f"‖S‖∞ = {m.S_inf:.3f}", (m.w_S, db(m.S_inf)), textcoords="offset points",
            xytext=(10, 8), color="C1")
ax.set_ylim(-80, 120)
ax.set_xlabel("frequency ω (rad/s)")
ax.set_ylabel("magnitude (dB)")
ax.set_title("SCARA joint 1, Table 4.6: ρ = 1e11, σ = 1e4")
ax.grid(True, which="both", alpha=0.3)
ax.legend()
plt.show()
