"""Reproduce Table 3's omnidirectional gait: the kinematic model and the contact engine,
and a plot of the CM paths (matplotlib). Run: python python/examples/table3_reproduce.py [OUT.png]"""

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import wormesh

gait = wormesh.Gait.preset("table3")
model = wormesh.predict(gait, cycles=5)
sim = wormesh.simulate(gait, cycles=5)
for name, r in (("kinematic model", model), ("shape engine", sim)):
    print(f"{name:16s} v_x {r.v_x_mm_s:7.3f} mm/s  v_y {r.v_y_mm_s:7.3f} mm/s  "
          f"direction {r.direction_deg:6.1f} deg")

fig, ax = plt.subplots(figsize=(6, 6))
for k, body in enumerate(sim.bodies[1:]):
    ax.plot(sim.cms[:, k, 0] * 1e3, sim.cms[:, k, 1] * 1e3, lw=0.8, label=body if k < 9 else None)
ax.plot(sim.com[:, 0] * 1e3, sim.com[:, 1] * 1e3, "k-", lw=2, label="COM")
ax.set(xlabel="X_g (mm)", ylabel="Y_g (mm)", title="table3 on the shape engine: CM paths, 5 cycles")
ax.set_aspect("equal")
ax.legend(fontsize=7, ncol=2)
out = sys.argv[1] if len(sys.argv) > 1 else "table3_paths.png"
fig.savefig(out, dpi=120)
print("wrote", out)
