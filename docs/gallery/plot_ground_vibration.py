"""
Ground vibration beside the track
=================================

``examples/soft_soil_passage.toml``: a bogie at 70 m/s on the ballasted track over soft soil,
near the soil's critical speed; the quasi-static vibration of the ground's surface 0, 10
and 20 m from the track as the bogie passes.
"""

from pathlib import Path

import matplotlib.pyplot as plt

from fourtrack.study import ground_vibration
from fourtrack.study.scenario import load_scenario

root = next(p for p in (Path.cwd(), *Path.cwd().parents) if (p / "examples").is_dir())
scenario = load_scenario(root / "examples" / "soft_soil_passage.toml")
r = ground_vibration.study(scenario)[0]
h = r.histories

fig, ax = plt.subplots(figsize=(7, 4))
for j, (x, y) in enumerate(h.points):
    ax.plot(h.t, 1e3 * h.displacement[j], label=f"x = {x:g} m, y = {y:g} m")
ax.set(xlabel="time (s)", ylabel="vertical displacement (mm, down)",
       title=f"ground surface, bogie at {r.speed:g} m/s on soft soil")
ax.legend()
ax.grid(True, alpha=0.3)
