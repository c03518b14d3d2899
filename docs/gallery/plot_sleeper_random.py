"""
Rail roughness on the sleepers: the bay-averaged PSD and its sleeper sidebands
===============================================================================

The paper's bogie on its linearised Hertz springs on the UIC60 rail on monoblock sleepers at
0.6 m, at 80 m/s over a short-wave roughness (wavelengths 1 m to 5 cm, one-third-octave
levels of 20, 10 and 0 dB re 1 um at 1 m, 20 cm and 5 cm: 80 Hz to 1.6 kHz at this speed).  On the sleepers the response to a stationary
profile is cyclostationary: every profile harmonic at ``f'`` drives the contact at ``f' + q
v / d`` too.  The PSD shown is the bay average, the sum of those sidebands (``q = -4 .. 4``;
the sleeper-passing frequency ``v / d = 133 Hz`` and its multiples are marked); below 80 Hz
and above 1.6 kHz it is sidebands alone.  The input frequencies are refined where the power
is until the RMS is known to 1 % (the sharp peak near 1 kHz is the rail's pinned-pinned
resonance, which the catalog rail, undamped itself, barely damps).
"""

import matplotlib.pyplot as plt
import numpy as np

import fourtrack
from fourtrack.runtime.excitation.spectra import TableSpectrum

track = fourtrack.SleeperTrack.from_catalog("rail_on_sleepers", "rail_on_sleepers_uic60")
bogie = fourtrack.Vehicle.from_catalog("bogie_5dof_hertz", "bogie_5dof_hertz_paper")
rough = TableSpectrum.from_roughness_levels([1.0, 0.2, 0.05], [20.0, 10.0, 0.0], name="rough")
v = 80.0
fd = v / track.spacing
axis = np.geomspace(10.0, v / 0.05 + 4 * fd, 3000)    # the sidebands reach below the band
rnd = fourtrack.sleeper_stationary_response(track, fourtrack.Train([bogie]), v, rough,
                                            psd_frequency=axis)

fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
for i in range(rnd.psd_contact_force.shape[1]):
    ax.loglog(rnd.frequency, rnd.psd_contact_force[:, i],
              label=f"wheel {i + 1}: RMS {rnd.rms['contact_force'][i] / 1e3:.2f} kN "
                    f"(+- {rnd.rms_error['contact_force'][i] / 1e3:.3f})")
for m in range(1, int(rnd.frequency[-1] / fd) + 1):
    ax.axvline(m * fd, color="0.6", lw=0.7, ls=":")
band = v / np.array([1.0, 0.05])
ax.axvspan(*band, color="0.9", zorder=0, label="the profile's band")
ax.set(xlabel="frequency (Hz)", ylabel="PSD of the contact force (N^2/Hz)",
       ylim=(rnd.psd_contact_force.max() * 1e-8, rnd.psd_contact_force.max() * 3),
       title=f"short-wave roughness at {v:g} m/s on sleepers "
             f"({rnd.approximations['input_frequencies']} input frequencies)")
ax.legend(fontsize=8)
ax.grid(True, which="both", alpha=0.3)
