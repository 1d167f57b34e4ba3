"""
The SCARA bench with friction (fig. 4.12)
=========================================

The SCARA bench of fig. 4.12 with joint friction: the PD sticks, the 2DOF does not.

``scara-bench`` is the dissertation's bench experiment (sec. 4.4.4) as a simulated
stand-in: digital controllers at 1 ms, and joint friction on joints 1 and 2 (the PUMA
560's Coulomb and viscous values, Corke and Armstrong-Hélouvry 1994, taken to the link
through the gear ratios; the dissertation gives none). The PD sticks with a steady error,
as in fig. 4.12; the 2DOF breaks free and nulls it (joint 1 at 6.1 s, just past the
figure's 6 s).

The scenario's ``[friction]`` table can be replaced from Python, here by friction twice
as large on joint 2.
"""

from dataclasses import replace

import numpy as np

import twodof
from twodof import plots
from twodof.sim.scenario import load_scenario

scn = load_scenario("scara-bench")
print(scn.friction)
# fig. 4.12 ends at 6 s; joint 1 of the 2DOF breaks free just after it, so run 8 s
results = {c: twodof.simulate(scn, c, duration=8.0) for c in ("pd", "2dof")}
for name, res in results.items():
    m = res.metrics()
    print(f"{name:5s} |e| at the end: {m[0].ss_end:.1e}, {m[1].ss_end:.1e} rad")
fig = plots.time_response_figure(results, title="scara-bench (fig. 4.12)", joints=[0, 1])

# %%
# Twice the Coulomb friction on joint 2.
f = scn.friction
stronger = replace(f, coulomb=np.asarray(f.coulomb) * [1, 2, 1, 1])
res = twodof.simulate(replace(scn, friction=stronger), "2dof", duration=8.0)
print("2DOF, twice the Coulomb friction on joint 2: |e2| at the end =",
      f"{res.metrics()[1].ss_end:.1e} rad")
