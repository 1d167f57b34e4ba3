"""
The run-time loop and its log
=============================

The SCARA bench run in the fixed-rate loop for 2 s, and its log plotted.

``twodof run`` runs a scenario's digital controllers in the fixed-rate loop of appendix
C against the simulated robot (``SimulatedRobot``, a ros2_control-shaped hardware
interface: ``read_state`` / ``write_command``), here the SCARA bench at 1 kHz for 2 s,
back to back (``realtime=False``: as fast as the machine goes, the same numbers). The log
is streamed to ``<log>.stream`` while the loop runs and becomes ``<log>.csv`` and
``<log>.mat`` at the end: per joint the set-point r, position q, speed qd, command u and
the code of the active controller.
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from twodof.runtime.run import run_scenario

log = Path(tempfile.mkdtemp()) / "bench"
report, loop = run_scenario("scara-bench", rate=1000, duration=2.0, log=log, realtime=False)
print(f"{report.cycles} cycles, {report.missed} missed deadlines, stop: {report.stop_reason}")
print("files:", [Path(p).name for p in report.log_files])

# %%
# The CSV has one row per cycle: ``t``, then ``r_<joint>``, ``q_<joint>``, ``qd_<joint>``,
# ``u_<joint>`` and ``controller_<joint>`` for every joint.
data = np.genfromtxt(log.with_name("bench.csv"), delimiter=",", names=True)
names = data.dtype.names
print(names[:6], "...")
joints = [n[2:] for n in names if n.startswith("q_")]

fig, axes = plt.subplots(2, 2, sharex=True, figsize=(10, 5.5), layout="constrained")
for j, jn in enumerate(joints[:2]):
    axes[0, j].plot(data["t"], data[f"r_{jn}"] - data[f"q_{jn}"], color="C0")
    axes[0, j].set_title(jn)
    axes[0, j].set_ylabel("e = r − q (rad)")
    axes[1, j].plot(data["t"], data[f"u_{jn}"], color="C3")
    axes[1, j].set_ylabel("u (N m)")
    axes[1, j].set_xlabel("time t (s)")
for ax in axes.flat:
    ax.grid(alpha=0.3)
fig.suptitle("twodof run scara-bench: the log")
plt.show()
