"""
A rail on discrete sleepers: pinned-pinned resonance and sleeper-passing harmonics
==================================================================================

The UIC60 rail on concrete monoblock sleepers at 0.6 m (``rail_on_sleepers_uic60``).  Top:
the point receptance at rest over a sleeper and at mid-span, exact by the residues of the
Floquet integral: the two differ most at the pinned-pinned resonance near 1 kHz (a peak at
mid-span, an anti-resonance over the sleeper), which a continuous track cannot show.
Bottom: a harmonic load of 1 kHz passing a sleeper at 30 m/s: the rail under it moves at the
load's frequency and at the sidebands ``f + n v / d`` (``n = -2 .. 2``; ``v / d = 50 Hz``), the
parametric excitation of the sleepers.  Below: the same harmonics over the whole band at
30 m/s, each a sum of residues at the moving Floquet poles (``residue_poles`` of them a
frequency, confirmed complete by the argument principle; the quadrature takes over where not).
"""

import matplotlib.pyplot as plt
import numpy as np

import fourtrack
from fourtrack.runtime.sleepers.track import SIDEBANDS

track = fourtrack.SleeperTrack.from_catalog("rail_on_sleepers", "rail_on_sleepers_uic60")
d = track.spacing
f = np.geomspace(20.0, 5000.0, 800)
over = track.receptance(2 * np.pi * f, 0.0)
mid = track.receptance(2 * np.pi * f, d / 2)

v, f_load = 30.0, 1000.0
side = track.moving_receptance(2 * np.pi * np.array([f_load]), v, 0.0)
lines = f_load + np.array(SIDEBANDS) * v / d

band = track.moving_receptance(2 * np.pi * f, v, 0.0)
print(f"{np.mean(band.poles > 0):.1%} of {f.size} frequencies by residues, up to "
      f"{band.poles.max()} poles; largest error estimate "
      f"{np.max(band.error / np.abs(band.values).max(axis=1)):.1e} of |W_0|")

fig, (ax, bx, cx) = plt.subplots(3, 1, figsize=(7, 10), constrained_layout=True)
ax.loglog(f, np.abs(over), label="over a sleeper")
ax.loglog(f, np.abs(mid), label="mid-span")
ax.set(xlabel="frequency (Hz)", ylabel="|receptance| (m/N)",
       title="UIC60 on monoblock sleepers at 0.6 m, at rest")
ax.legend()
ax.grid(True, which="both", alpha=0.3)
bx.stem(lines, np.abs(side.values[0]))
bx.set(xlabel="frequency of the rail's motion under the load (Hz)",
       ylabel="|W_n / F| (m/N)", yscale="log",
       title=f"{f_load:g} Hz load passing a sleeper at {v:g} m/s: harmonics f + n v / d")
bx.grid(True, which="both", alpha=0.3)
for n in (0, 1, 2):
    cx.loglog(f, np.abs(band.values[:, SIDEBANDS.index(n)]), label=f"|W_{n} / F|")
cx.loglog(f, np.abs((over + mid) / 2), "k:", lw=1, label="at rest: mean of sleeper, mid-span")
cx.set(xlabel="frequency of the load (Hz)", ylabel="(m/N)",
       title=f"the harmonics of a load passing a sleeper at {v:g} m/s")
cx.legend(loc="lower left", fontsize="small")
cx.grid(True, which="both", alpha=0.3)
plt.show()
