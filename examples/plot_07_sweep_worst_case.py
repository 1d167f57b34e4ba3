"""
1,000 robots and the worst of them
==================================

A batch run: 1,000 variants of the planar robot, the mass of link 2 from 1.2 to 1.8 kg and
the payload picked up at 4 s from 0 to 0.6 kg, in one call of the compiled engine, metrics
only (the memory of 1,000 metrics, not of 1,000 trajectories; about 1-3 s here). Then the
worst variant is run again alone, with its trajectories, and gives the same metric.

``twodof sweep`` does the same from a sweep file, with sampling (Sobol, Latin hypercube,
grid), chunks written to Parquet, resume and Dask (``pip install "twodof[sweep]"``).
"""

import matplotlib.pyplot as plt
import numpy as np

import twodof

rng = np.random.default_rng(0)
N = 1000
m2 = rng.uniform(1.2, 1.8, N)
batch = {c: twodof.simulate("planar-rigid", c, params={"m2": m2}, metrics_only=True)
         for c in ("2dof", "pid")}

max_e = {c: np.array([b.metrics(v)[1].max_abs_e for v in range(N)]) for c, b in batch.items()}
end_e = {c: np.array([b.metrics(v)[1].ss_end for v in range(N)]) for c, b in batch.items()}
worst = int(np.argmax(max_e["2dof"]))
print(f"2DOF: worst max |e2| = {max_e['2dof'][worst]:.3e} rad at m2 = {m2[worst]:.4f} kg")
print(f"2DOF: every variant ends within 1e-4 rad: {bool(np.all(end_e['2dof'] < 1e-4))}")
print(f"PID:  variants ending within 1e-4 rad: {int(np.sum(end_e['pid'] < 1e-4))} of {N}")

# %%
# The worst variant alone, with its trajectories: the same number to the last bit.
alone = twodof.simulate("planar-rigid", "2dof", params={"m2": m2[worst]})
print("re-run alone:", alone.metrics()[1].max_abs_e == max_e["2dof"][worst])

fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4), layout="constrained")
for c, color in (("2dof", "C0"), ("pid", "C2")):
    ax1.plot(m2, max_e[c], ".", ms=3, color=color, label=c.upper())
    ax2.semilogy(m2, end_e[c], ".", ms=3, color=color, label=c.upper())
ax1.plot(m2[worst], max_e["2dof"][worst], "o", mfc="none", ms=10, color="C3",
         label="worst 2DOF variant")
ax1.set_xlabel("link 2 mass m2 (kg)")
ax1.set_ylabel("max |e2| (rad)")
ax2.axhline(1e-4, color="0.4", ls=":", label="1e-4 rad band")
ax2.set_xlabel("link 2 mass m2 (kg)")
ax2.set_ylabel("|e2| in the last 0.1 s (rad)")
for ax in (ax1, ax2):
    ax.grid(alpha=0.3)
    ax.legend()
fig.suptitle(f"planar-rigid, {N} variants of m2")

fig2, ax = plt.subplots(figsize=(7, 3.5), layout="constrained")
ax.plot(alone.t, alone.e[:, 1], color="C0")
ax.set_xlabel("time t (s)")
ax.set_ylabel("e2 (rad)")
ax.set_title(f"the worst 2DOF variant, m2 = {m2[worst]:.3f} kg")
ax.grid(alpha=0.3)
plt.show()
