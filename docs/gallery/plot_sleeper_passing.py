"""
A bogie rolling over the sleepers: the sleeper-passing excitation on a smooth rail
==================================================================================

The paper's bogie on its linearised Hertz springs (``bogie_5dof_hertz_paper``) on the UIC60
rail on monoblock sleepers at 0.6 m, at 60 and 80 m/s on a perfectly smooth rail.  The
wheels ride on the rail's static deflection, larger at mid-span than over a sleeper, and the
rail answers their forces with every Floquet harmonic: the steady contact forces are
periodic in ``d / v``.  Top: both wheels' forces over one bay at 80 m/s (the rear wheel,
2.5 m behind, is 4.17 bays behind: it meets the sleepers at another phase).  Bottom: the
leading wheel's spectrum, harmonics ``m v / d`` only (100 and 133 Hz and their multiples).
"""

import matplotlib.pyplot as plt
import numpy as np

import fourtrack

track = fourtrack.SleeperTrack.from_catalog("rail_on_sleepers", "rail_on_sleepers_uic60")
bogie = fourtrack.Vehicle.from_catalog("bogie_5dof_hertz", "bogie_5dof_hertz_paper")
train = fourtrack.Train([bogie])
runs = {v: fourtrack.sleeper_passing(track, train, v) for v in (60.0, 80.0)}

fig, (ax, bx) = plt.subplots(2, 1, figsize=(7, 7), constrained_layout=True)
t, force, _ = runs[80.0].history(256)
for i in range(force.shape[1]):
    ax.plot(t / runs[80.0].period, force[:, i] / 1e3, label=f"wheel {i + 1}")
ax.axhline(runs[80.0].static_load[0] / 1e3, color="0.5", lw=0.8, ls="--", label="static load")
ax.set(xlabel="leading wheel's position past a sleeper (bays)", ylabel="contact force (kN)",
       title="bogie at 80 m/s on a smooth rail over sleepers at 0.6 m")
ax.legend()
for v, r in runs.items():
    pos = r.orders > 0
    amp = 2 * np.abs(r.force[pos, 0])
    bx.semilogy(r.frequency[pos], amp, "o-", ms=4,
                label=f"v = {v:g} m/s (truncation {r.truncation:.0f} N)")
bx.set(xlabel="frequency (Hz)", ylabel="leading wheel's force amplitude (N)",
       title="harmonics of the sleeper-passing frequency v / d")
bx.legend()
for a in (ax, bx):
    a.grid(True, alpha=0.3)
plt.show()
