"""
A wheel flat with loss of contact
=================================

The 40 mm flat of :doc:`plot_wheel_flat`, now with Hertz's law ``P = C_H delta^1.5`` and no
tension: a passage in time from the static state (:func:`fourtrack.hertz_passage`).  Beside
it the linear model with the Hertz spring linearised at the static load (the bogie's contact
springs), whose total force goes below zero where the real wheel would lift off.  At
60 m/s the nonlinear wheel leaves the rail for about 0.75 ms, then lands: the impact force
after the landing is what the linear model cannot give.
"""

import warnings

import matplotlib.pyplot as plt

import fourtrack

track = fourtrack.Track.from_catalog("slab_track", "slab_track_paper")
bogie = fourtrack.Train((fourtrack.Vehicle.from_catalog("bogie_5dof_hertz",
                                                        "bogie_5dof_hertz_paper"),))
flat = fourtrack.WheelFlat(length=0.04, radius=0.46, start=1.0)
v = 60.0
with warnings.catch_warnings():
    warnings.simplefilter("ignore")          # the linear model's contact-loss warning
    linear = fourtrack.simulate(track, bogie, v, fourtrack.CosineDip(0.0, 1.0, 0.0),
                                wheel_irregularities={0: flat}, tol=1e-5)
C_H = fourtrack.hertz_coefficient(wheel_radius=0.46, rail_radius=0.30)
hertz = fourtrack.hertz_passage(track, bogie, v, C_H, t_end=0.15,
                                wheel_irregularities={0: flat}, tol=1e-5)

fig, ax = plt.subplots(figsize=(7, 4))
hit = 1.0 / v                                # the flat meets the rail
for sim, label in ((linear, "linear (permanent contact)"), (hertz, "Hertz, loss of contact")):
    near = (sim.time > hit - 2e-3) & (sim.time < hit + 12e-3)
    ax.plot(1e3 * (sim.time[near] - hit), sim.total_contact_force[near, 0] / 1e3, label=label)
ax.axhline(0.0, color="k", lw=0.8)
ax.set(xlabel="time after the flat meets the rail (ms)",
       ylabel="total contact force, wheel 1 (kN)",
       title=f"40 mm wheel flat at {v:g} m/s on the slab track")
ax.legend()
ax.grid(True, alpha=0.3)
low, lost = hertz.contact_loss()
print(f"Hertz: {hertz.total_contact_force[:, 0].max() / 1e3:.1f} kN at most, "
      f"{low[0] / 1e3:.2f} kN at least, {1e3 * lost[0]:.2f} ms without contact; "
      f"linear: {linear.total_contact_force[:, 0].min() / 1e3:.1f} kN at least")
