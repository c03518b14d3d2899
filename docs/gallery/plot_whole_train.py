"""
A whole train: two four-axle cars over a dip
============================================

Two cars of four wheelsets each (the bogies of Table 3), 26.4 m apart, at 80 m/s over the same 2 m dip:
each wheel meets the dip in turn, and the wheels that have passed it still feel it through
the track.  The contact solve of the whole train takes the rail's waves from wheel to wheel.
"""

import matplotlib.pyplot as plt

import fourtrack

track = fourtrack.Track.from_catalog("slab_track", "slab_track_paper")
car = fourtrack.Vehicle.from_catalog("car_10dof", "car_10dof_paper_table3")
second = fourtrack.Vehicle.from_catalog("car_10dof", "car_10dof_paper_table3", position=26.4)
train = fourtrack.Train((car, second))
sim = fourtrack.simulate(track, train, 80.0, fourtrack.CosineDip(-1.0, 2.0, 1e-3))

fig, ax = plt.subplots(figsize=(7, 4))
for i, l_i in enumerate(train.wheel_positions):
    ax.plot(sim.time, sim.contact_force[:, i] / 1e3 - 2 * i, lw=0.8,
            label=f"wheel {i + 1} (l = {l_i:.1f} m)")
ax.set(xlabel="time (s)", ylabel="dynamic contact force (kN), offset 2 kN per wheel",
       title="two cars at 80 m/s over a 2 m, 1 mm dip")
ax.legend(fontsize=7, ncol=2)
ax.grid(True, alpha=0.3)
