"""
Your own arm from its URDF
==========================

A two-link arm written as a URDF, designed joint by joint and simulated in a scenario
of your own.

Any serial arm described by a URDF: Pinocchio reads it (``pip install "twodof[urdf]"``),
its joint models (2.8) are bounded over the joint limits, and one 2DOF controller is
designed per joint, with a PD and a PID baseline from the same models. Here a two-link
arm in a vertical plane, written out in a few lines, then simulated in a scenario of
your own: a 1 s move of both joints, then a 1 kg payload at the flange.
"""

import tempfile
from pathlib import Path

import twodof
from twodof import plots, robots
from twodof.robot_design import design_robot

URDF = """<robot name="two_link">
  <link name="base"/>
  <link name="upper">
    <inertial><origin xyz="0.25 0 0"/><mass value="4.0"/>
      <inertia ixx="0.01" iyy="0.09" izz="0.09" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="fore">
    <inertial><origin xyz="0.2 0 0"/><mass value="2.0"/>
      <inertia ixx="0.005" iyy="0.03" izz="0.03" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/>
    <axis xyz="0 1 0"/><limit lower="-3.1" upper="3.1" effort="200" velocity="3"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="100" velocity="3"/></joint>
</robot>
"""

work = Path(tempfile.mkdtemp())
(work / "arm.urdf").write_text(URDF)
arm = robots.from_urdf(work / "arm.urdf")
print(arm.n, "joints:", arm.joint_names, " g =", arm.params["g"], "m/s^2")

design = design_robot(arm, rho=1e11, sigma=1e4)
for j in design.joints:
    print(j.name, "S_inf =", round(j.loops["2dof"]["S_inf"], 3))

# %%
# A scenario of your own names the URDF next to it (``urdf = "arm.urdf"``): the plant
# simulated and the model the controllers are designed on (here both the URDF), the
# reference, the events and the controllers; the PD's gains are the baseline
# ``design_robot`` placed (``twodof design-robot`` prints the same table).
kp = [round(j.pd.Kp, 1) for j in design.joints]
kd = [round(j.pd.Kd, 2) for j in design.joints]
(work / "arm.toml").write_text(f"""
name = "two-link"
[robot]
urdf = "arm.urdf"
[design]
params = "nominal"
mode = "regulation"
[simulation]
duration = 4.0
dt = 0.001
[reference]
kind = "lspb"
start = [0.0, 0.0]
goal = [0.5, -0.5]
t0 = 0.0
tf = 1.0
[[events]]
t = 2.0
kind = "load"
mL = 1.0
JL = 0.001
[controllers.2dof]
rho = [1e11, 1e11]
sigma = [1e4, 1e4]
[controllers.pd]
Kp = {kp}
Kd = {kd}
""")
results = twodof.simulate(work / "arm.toml", "all")
for name, res in results.items():
    print(name, "max |e| per joint:", [f"{m.max_abs_e:.3g}" for m in res.metrics()],
          " |e| at the end:", [f"{m.ss_end:.1g}" for m in res.metrics()])
fig = plots.time_response_figure(results, title="your own two-link arm")
