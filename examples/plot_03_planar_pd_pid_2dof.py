"""
PD, PID and 2DOF on the planar robot
====================================

The experiment of sec. 4.3.3 (figs. 4.4-4.6): three controllers on the planar robot.

The shipped scenario ``planar-rigid``: the
two-link planar robot with its real parameters (Table 4.1) follows a 2 s move, picks up
a 0.6 kg load at 4 s and takes a 5 N m torque disturbance at 6 s. Each controller is
designed on the nominal model without the load. The 2DOF's internal model of a step
(3.52) nulls the error after each event; the PD keeps an offset; the PID nulls it slowly.
"""

import twodof
from twodof import plots

results = twodof.simulate("planar-rigid", controller="all")   # {"2dof": ..., "pd": ..., "pid": ...}
for name, res in results.items():
    m = res.metrics()
    print(f"{name:5s} max|e| = {m[0].max_abs_e:.2e}, {m[1].max_abs_e:.2e} rad;"
          f"  |e| at 10 s = {m[0].ss_end:.1e}, {m[1].ss_end:.1e} rad")

# %%
# Error and torque per joint, one column per controller (the dissertation's layout);
# the dashed lines are the events.
fig = plots.time_response_figure(results, title="planar-rigid (figs. 4.4-4.6)")
