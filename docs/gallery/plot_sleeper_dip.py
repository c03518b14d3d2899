"""
A bogie over a rail dip on the sleepers: linear springs and Hertz's law, in time
================================================================================

The paper's bogie (``bogie_5dof_hertz_paper``) at 80 m/s over a 0.8 mm, 2 m cosine dip on
the UIC60 rail on monoblock sleepers at 0.6 m.  Before the dip the forces are the steady
sleeper-passing forces (133 Hz and its harmonics); the dip adds its own, which the sleepers
modulate.  Solid: the linearised contact springs; dashed: Hertz's law with loss of contact
(the same stiffness at the static load): the two differ by about the square of the force's
swing, a few hundred newtons here (printed), too little to see on this scale.  Each run
carries what it approximated (``accuracy``).
"""

import matplotlib.pyplot as plt

import fourtrack
from fourtrack.runtime.contact.hertz import linearised_stiffness

track = fourtrack.SleeperTrack.from_catalog("rail_on_sleepers", "rail_on_sleepers_uic60")
C_H = fourtrack.hertz_coefficient(0.46, 0.3)
bogie = fourtrack.Vehicle.from_catalog("bogie_5dof_hertz", "bogie_5dof_hertz_paper")
k_H = linearised_stiffness(fourtrack.Train([bogie]).static_wheel_loads(), C_H)
# the springs linearised from Hertz's law at the static loads: both runs are one contact
bogie = fourtrack.Vehicle.from_catalog("bogie_5dof_hertz", "bogie_5dof_hertz_paper",
                                       overrides={"k_H_wheel_1": k_H[0],
                                                  "k_H_wheel_2": k_H[1]})
train = fourtrack.Train([bogie])
dip = fourtrack.CosineDip(start=2.0, length=2.0, depth=8e-4)
linear = fourtrack.sleeper_track_passage(track, train, 80.0, dip, t_end=0.12)
hertz = fourtrack.sleeper_track_passage(track, train, 80.0, dip, law="hertz",
                                        coefficient=C_H, t_end=0.12)
print(linear.accuracy)
print(f"largest difference Hertz - linear: "
      f"{abs(hertz.contact_force - linear.contact_force).max():.0f} N")

fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
for i, c in enumerate(("C0", "C1")):
    ax.plot(linear.time * 1e3, linear.total_contact_force[:, i] / 1e3, c,
            label=f"wheel {i + 1}, linear springs")
    ax.plot(hertz.time * 1e3, hertz.total_contact_force[:, i] / 1e3, c, ls="--",
            label=f"wheel {i + 1}, Hertz")
ax.axhline(linear.static_load[0] / 1e3, color="0.5", lw=0.8, ls=":", label="static load")
ax.axvspan(2.0 / 80.0 * 1e3, 4.0 / 80.0 * 1e3, color="0.9", label="leading wheel in the dip")
ax.set(xlabel="time (ms; leading wheel over a sleeper at 0)", ylabel="contact force (kN)",
       title="bogie at 80 m/s over a 0.8 mm, 2 m dip on sleepers at 0.6 m")
ax.set_ylim(top=1.25 * linear.total_contact_force.max() / 1e3)
ax.legend(fontsize=7, ncol=3, loc="upper center")
ax.grid(True, alpha=0.3)
plt.show()
