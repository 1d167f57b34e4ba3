"""
Flexible joints: the cascade of chapter 5
=========================================

The cascade of chapter 5 on the planar robot with elastic joints.

``planar-flexible``: the planar robot with elastic joints (Spong's model (2.17)-(2.19),
stiffness and rotor inertias of Table 5.1). The cascade on inverse dynamics (5.8)-(5.15)
computes the desired elastic torque z_d (5.10) and the motor torque u (5.13) with the
nominal model, a 2DOF or a PD controller in each stage. The rigid robot's 2DOF applied to
the links directly diverges (the scenario expects it: ``diverges = true``).
"""

import twodof
from twodof import plots

# on_diverge="mark": a run that diverges is kept up to that time, not raised
results = twodof.simulate("planar-flexible", "all", on_diverge="mark")
for name, res in results.items():
    at = res.meta.get("diverged_at")          # per variant; None when it did not
    status = f"diverged at {at[0]:.2f} s" if at is not None else \
        f"|e| at the end: {res.metrics()[0].ss_end:.1e}, {res.metrics()[1].ss_end:.1e} rad"
    print(f"{name:11s} {status}")

fig = plots.time_response_figure(results, title="planar-flexible (figs. 5.4, 5.5)")

# %%
# The link angles q and the rotor angles qM of the 2DOF cascade: the springs twist by
# the elastic torque over the stiffness.
import matplotlib.pyplot as plt

res = results["2dof"]
fig2, ax = plt.subplots(figsize=(7, 3.5), layout="constrained")
for j in range(res.n):
    ax.plot(res.t, res.extra["qM"][:, j] - res.q[:, j], label=f"qM{j + 1} − q{j + 1}")
ax.set_xlabel("time t (s)")
ax.set_ylabel("spring twist (rad)")
ax.grid(alpha=0.3)
ax.legend()
plt.show()
