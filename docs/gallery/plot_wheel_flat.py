"""
A wheel flat
============

A 40 mm flat on the leading wheel of the bogie with linearised Hertz contact springs, at
30 m/s on the slab track: the flat strikes once per revolution.  The model keeps the wheel
in contact; where the total force (static plus dynamic) would go below zero the result is
not physical, and a warning says so.
"""

import warnings

import matplotlib.pyplot as plt
import numpy as np

import fourtrack

track = fourtrack.Track.from_catalog("slab_track", "slab_track_paper")
bogie = fourtrack.Vehicle.from_catalog("bogie_5dof_hertz", "bogie_5dof_hertz_paper")
flat = fourtrack.WheelFlat(length=0.04, radius=0.46)
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    sim = fourtrack.simulate(track, fourtrack.Train((bogie,)), 30.0,
                             fourtrack.CosineDip(0.0, 1.0, 0.0),
                             wheel_irregularities={0: flat})
total = sim.total_contact_force / 1e3

fig, ax = plt.subplots(figsize=(7, 4))
ax.plot(sim.time, total[:, 0], label="wheel 1 (flat)")
ax.plot(sim.time, total[:, 1], label="wheel 2")
ax.axhline(0.0, color="k", lw=0.8)
ax.set(xlabel="time (s)", ylabel="total contact force (kN)",
       title="40 mm wheel flat at 30 m/s" + (" (loses contact: see the warning)"
                                             if caught else ""))
ax.legend()
ax.grid(True, alpha=0.3)
print(np.round(total.min(axis=0), 2), "kN at least")
