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

Lower limits (ISO 3095's, from your copy of the standard: their table is not shipped) come
from a CSV file with a ``# source:`` line, as ``fourtrack decay ... --limits FILE`` reads it;
the numbers below are made up for the example, not the standard's.
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import fourtrack
from fourtrack.runtime.track.decay import decay_rate
from fourtrack.study.track_at_rest import read_decay_limits

track = fourtrack.Track.from_catalog("slab_track", "slab_track_paper")
d = decay_rate(track, bay=0.6)

fig, ax = plt.subplots(figsize=(7, 4))
ax.semilogx(d.band_centre_hz, d.decay_rate_db_per_m, "o-", label="EN 15461 sum")
ax.semilogx(d.band_centre_hz, d.exact_decay_db_per_m, "s--", label="least-decaying wave")

with tempfile.TemporaryDirectory() as tmp:
    path = Path(tmp) / "limits.csv"
    path.write_text("# source: made-up numbers for this example, not ISO 3095\n"
                    "band_centre_hz,limit_db_per_m\n"
                    "100,2\n125,2\n160,1\n200,1\n250,0.5\n315,0.5\n400,0.3\n500,0.3\n")
    limits = read_decay_limits(path)
limit = limits.at(d.band_centre_hz)
ax.semilogx(d.band_centre_hz, limit, "k:", drawstyle="steps-mid",
            label=f"lower limit ({limits.source})")
passes = d.decay_rate_db_per_m >= limit            # False where either is NaN
print("bands that pass:", d.band_centre_hz[passes].tolist())
print("bands below the limit:",
      d.band_centre_hz[np.isfinite(limit) & (d.decay_rate_db_per_m < limit)].tolist())
ax.set(xlabel="band centre (Hz)", ylabel="decay rate (dB/m)", yscale="log",
       title="decay rate of the slab track (Table 1)")
ax.legend(fontsize=8)
ax.grid(True, which="both", alpha=0.3)
