"""
The paper's Fig. 7: a bogie over a cosine dip
=============================================

The five-DOF bogie of Table 3 at 80 m/s over a 1 mm deep, 2 m long cosine dip on the slab
track: the dynamic contact forces of both wheels (the second wheel is loaded before it
reaches the dip, through the bogie and through the track) and the rail at the fixed point
``x = 0``.  The histories converge to the default tolerance (1e-4 of their peaks).
"""

import matplotlib.pyplot as plt

import fourtrack

track = fourtrack.Track.from_catalog("slab_track", "slab_track_paper")
bogie = fourtrack.Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper")
dip = fourtrack.CosineDip(start=-1.0, length=2.0, depth=1e-3)
sim = fourtrack.simulate(track, fourtrack.Train((bogie,)), 80.0, dip, points=[0.0])

fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
for i in range(sim.contact_force.shape[1]):
    top.plot(sim.time, sim.contact_force[:, i] / 1e3, label=f"wheel {i + 1}")
top.set(ylabel="dynamic contact force (kN)", title="bogie (Table 3) at 80 m/s over a 2 m dip")
top.legend()
bottom.plot(sim.time, 1e3 * sim.point_displacement[:, 0], color="k")
bottom.set(xlabel="time (s)", ylabel="rail at x = 0 (mm)", xlim=(-0.1, 0.2))
for ax in (top, bottom):
    ax.grid(True, alpha=0.3)
