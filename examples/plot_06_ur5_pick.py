"""
A UR5 picks up a payload
========================

A six-joint arm from its URDF moves, picks up 2 kg and rejects a disturbance, under
2DOF, PD and PID control.

``ur5-pick``: the 6-joint UR5 of example-robot-data from its URDF (``pip install
"twodof[urdf]"``), beyond the dissertation. The simulated arm is not its description:
every link's mass and inertia differ by 5-10 %. It moves in 2 s, picks up 2 kg at the
flange at 5 s and takes a step torque disturbance at 7.5 s. One 2DOF controller per
joint, designed on the URDF's joint models, against the PD and PID baselines placed on
the same models (``twodof design-robot ur5``).
"""

import twodof
from twodof import plots

results = twodof.simulate("ur5-pick", "all")
for name, res in results.items():
    worst = max(m.ss_end for m in res.metrics())
    print(f"{name:5s} largest |e| at 10 s over the six joints: {worst:.1e} rad")

# %%
# The shoulder and the elbow (joints 2 and 3) carry the payload; their error and torque:
fig = plots.time_response_figure(results, title="ur5-pick", joints=[1, 2])
