"""
Track decay rate (EN 15461)
===========================

The decay rate of the paper's slab track in one-third-octave bands, by EN 15461's sum of
transfer receptances at the standard's positions (0.6 m bays), beside the exact decay of the
least-decaying free wave.  Above 500 Hz the rail's waves decay so little on this lightly
damped track that the farthest position is not 10 dB below the direct one: the standard's
sum is not valid there, and those bands are left out (``NaN``).  The sum and the wave's decay
differ by design (the sum includes the near field at the excitation; the least-decaying wave
may be the slab's, which the rail's hammer test hardly sees).
"""

import matplotlib.pyplot as plt

import fourtrack
from fourtrack.runtime.track.decay import decay_rate

track = fourtrack.Track.from_catalog("slab_track", "slab_track_paper")
d = decay_rate(track, bay=0.6)

fig, ax = plt.subplots(figsize=(7, 4))
ax.semilogx(d.band_centre_hz, d.decay_rate_db_per_m, "o-", label="EN 15461 sum")
ax.semilogx(d.band_centre_hz, d.exact_decay_db_per_m, "s--", label="least-decaying wave")
ax.set(xlabel="band centre (Hz)", ylabel="decay rate (dB/m)", yscale="log",
       title="decay rate of the slab track (Table 1)")
ax.legend()
ax.grid(True, which="both", alpha=0.3)
