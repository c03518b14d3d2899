"""
Fitting the pads to a measured receptance
=========================================

A hammer test is simulated by the slab track's receptance at rest with 0.5 dB and 3 degree
noise; fourtrack then fits the pad's stiffness and damping from a start a factor 2 away
(weighted least squares on the log of the receptance, the exact Jacobian).
"""

import matplotlib.pyplot as plt
import numpy as np

import fourtrack
from fourtrack.runtime.inverse import fitting

truth = fourtrack.Track.from_catalog("slab_track", "slab_track_paper")
f = np.geomspace(20.0, 2000.0, 120)
rng = np.random.default_rng(1)
noise = 10 ** (rng.normal(0, 0.5, f.size) / 20) * np.exp(1j * np.radians(rng.normal(0, 3, f.size)))
measured = truth.receptance(2 * np.pi * f, 0.0) * noise

start = fourtrack.Track.from_catalog("slab_track", "slab_track_paper",
                                     {"k_pad": 2 * 3.3e7, "c_pad": 0.5 * 5.0e3})
fit = fitting.fit_receptance(start, f, measured, ["k_pad", "c_pad"])

fig, ax = plt.subplots(figsize=(7, 4))
ax.loglog(f, np.abs(measured), ".", label="measured (simulated, with noise)")
ax.loglog(f, np.abs(start.receptance(2 * np.pi * f, 0.0)), ":", label="start")
ax.loglog(f, np.abs(fit.fitted), label="fitted: " + ", ".join(
    f"{n} = {fit.parameters[n]:.3g}" for n in ("k_pad", "c_pad")))
ax.set(xlabel="frequency (Hz)", ylabel="|receptance| (m/N)", title="fit of k_pad and c_pad")
ax.legend(fontsize=8)
ax.grid(True, which="both", alpha=0.3)
