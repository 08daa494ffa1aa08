"""The paper's Fig. 5 from Python: load the bundled scenario, run it in
memory and plot the paths and the tracking errors with matplotlib.

    python examples/python/fig5.py [OUT.png]

Run from the repository root (bundled names are looked up in ./scenarios).
"""

import sys

import matplotlib

matplotlib.use("Agg")  # files only: no display needed
import matplotlib.pyplot as plt
import numpy as np

import shoal

out = sys.argv[1] if len(sys.argv) > 1 else "fig5.png"

sc = shoal.load("paper/fig5")
report = sc.check()  # the theorem's conditions, before running
assert report["exit_code"] == 0, "paper/fig5's conditions should hold"
r = sc.run()

# (time, agent, component) arrays: agent 0 is the virtual leader.
x, y = r.positions[..., 0], r.positions[..., 1]
error = np.hypot(r["ex"], r["ey"])[:, 1:]  # followers' position errors (m)
h = r.summary["h"]

fig, (paths, errs) = plt.subplots(1, 2, figsize=(12, 4.8), constrained_layout=True)
paths.plot(x[:, 0], y[:, 0], "k--", lw=1.5, label="leader", zorder=3)
for i in range(1, r.followers + 1):
    paths.plot(x[:, i], y[:, i], lw=1, label=f"follower {i}")
paths.set_aspect("equal", adjustable="datalim")
paths.set_xlabel("x (m)")
paths.set_ylabel("y (m)")
paths.set_title("paths")
paths.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8)

for i in range(r.followers):
    errs.semilogy(r.t, np.maximum(error[:, i], 1e-6), lw=1, label=f"follower {i + 1}")
errs.set_xlabel("t (s)")
errs.set_ylabel("position error |e| (m)")
errs.set_title(f"tracking error, law {r.summary['law']}, h = {h} s")
errs.grid(True, which="both", alpha=0.3)

fig.savefig(out, dpi=120)
status = r.summary["outcome"]["status"]
print(f"{out}: {r.followers} followers, outcome {status}, final error {error[-1].max():.3g} m")
