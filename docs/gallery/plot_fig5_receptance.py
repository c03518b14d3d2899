"""
The paper's Fig. 5: receptance of the slab track
================================================

The moving-contact receptance ``alpha(Omega, v) / (2 pi)`` (eq. 33) of the rail of the
paper's slab track (Table 1) at rest and at 80 and 160 m/s: the slab's resonance near 30 Hz
and the rail's near 120 Hz.  Exact, by residues.
"""

import matplotlib.pyplot as plt
import numpy as np

import fourtrack

track = fourtrack.Track.from_catalog("slab_track", "slab_track_paper")
f = np.linspace(1.0, 300.0, 600)                       # Hz
fig, ax = plt.subplots(figsize=(7, 4))
for v in (0.0, 80.0, 160.0):
    alpha = track.receptance(2 * np.pi * f, v)          # m/N
    ax.semilogy(f, np.abs(alpha), label=f"v = {v:g} m/s")
ax.set(xlabel="frequency (Hz)", ylabel="|receptance| (m/N)",
       title="rail receptance of the slab track (Table 1)")
ax.legend()
ax.grid(True, which="both", alpha=0.3)
