"""
A sweep: pad stiffness against line speed
=========================================

``examples/pad_stiffness_sweep.toml``: the bogie over the 2 m dip at three speeds and three
pad stiffnesses, run in this process (``workers=0``; ``fourtrack sweep`` runs it on Dask):
which pad keeps the contact force down at every speed?
"""

from pathlib import Path

import matplotlib.pyplot as plt

import fourtrack

root = next(p for p in (Path.cwd(), *Path.cwd().parents) if (p / "examples").is_dir())
study = fourtrack.sweep(root / "examples" / "pad_stiffness_sweep.toml", workers=0)
peak = study.peak_contact_force.max("wheel") / 1e3

fig, ax = plt.subplots(figsize=(7, 4))
pad = [d for d in peak.dims if d != "motion_speed"][0]
for k in peak[pad].values:
    ax.plot(peak.motion_speed, peak.sel({pad: k}), "o-", label=f"k_pad = {k:.3g} N/m")
ax.set(xlabel="speed (m/s)", ylabel="peak total contact force (kN, static + dynamic)",
       title="pad stiffness sweep")
ax.legend()
ax.grid(True, alpha=0.3)
