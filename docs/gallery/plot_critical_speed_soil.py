"""
Critical speed on soft soil
===========================

The ballasted track of Mezher et al. (2016) on their soft soil "profile 3": the dynamic
amplification of a moving constant load against its speed (peaks: the critical speeds), by
quadrature over the wavenumbers with the ground's stiffness ``K_g(k, omega)``.
"""

import matplotlib.pyplot as plt

from fourtrack.runtime.ground.soil import load_soil
from fourtrack.runtime.track.track import Track
from fourtrack.study import critical_speed

track = Track.from_catalog("ballasted_track_ground", "ballasted_track_ground_mezher")
s = critical_speed.study(track, load_soil("mezher_profile_3"), 3.0, (20.0, 150.0))

fig, ax = plt.subplots(figsize=(7, 4))
ax.plot(s.scanned_speeds, s.amplification)
for v in s.critical_speeds:
    ax.axvline(v, color="r", ls="--", lw=0.8)
ax.set(xlabel="speed (m/s)", ylabel="dynamic amplification of the rail's deflection",
       title="critical speeds: " + ", ".join(f"{v:.1f}" for v in s.critical_speeds) + " m/s")
ax.grid(True, alpha=0.3)
