"""
Stationary random response to a track-quality spectrum
======================================================

The bogie of Table 3 at 60 m/s over a rail with the German high-disturbance spectrum
(wavelengths 1 to 50 m): the PSD of the dynamic contact force of each wheel, and its RMS
over the band (with the quadrature's error estimate).
"""

import matplotlib.pyplot as plt

import fourtrack

track = fourtrack.Track.from_catalog("slab_track", "slab_track_paper")
bogie = fourtrack.Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper")
rnd = fourtrack.stationary_response(track, fourtrack.Train((bogie,)), 60.0,
                                    fourtrack.spectrum("german_high"))

fig, ax = plt.subplots(figsize=(7, 4))
for i in range(rnd.psd_contact_force.shape[1]):
    ax.loglog(rnd.frequency, rnd.psd_contact_force[:, i],
              label=f"wheel {i + 1}: RMS {rnd.rms['contact_force'][i] / 1e3:.2f} kN")
ax.set(xlabel="frequency (Hz)", ylabel="PSD of the contact force (N^2/Hz)",
       title="German high-disturbance profile, 60 m/s")
ax.legend()
ax.grid(True, which="both", alpha=0.3)
