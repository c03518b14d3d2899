"""Results of a study as an xarray Dataset, and their files (netCDF, CSV, JSON).

Conventions (the README's "Conventions"): SI units, half track, displacements positive downward,
contact forces positive downward on the rail, ``dw > 0`` a depression, wheel ``i`` at
``x = v t - l_i`` (the leading wheel passes ``x = 0`` at ``t = 0``).  Histories are the dynamic
part (response to the irregularity); ``*_dead_load`` variables are the moving dead load, and
a total is their sum.

Dataset of :func:`run` (dimensions in brackets):

- ``contact_force [speed, time, wheel]`` N; ``wheel_displacement``, ``rail_displacement``
  (rail at the moving contact), ``irregularity`` (``dw`` under the wheel) m;
  ``layer_displacement [speed, time, layer, wheel]`` m, every layer under the contacts;
- ``vehicle_displacement [speed, time, dof]`` m or rad (``dof_unit``);
- ``static_load [wheel]`` N, ``wheel_position [wheel]`` m (``l_i``), ``rail_dead_load
  [speed, wheel]`` m, ``contact_residual [speed]`` m (``max |w - w_rail - dw|``);
- ``min_total_contact_force [speed, wheel]`` N (static + dynamic; below zero the wheel would
  lift off, which the model does not allow for: a warning says so) and
  ``contact_loss_duration [speed, wheel]`` s;
- ``point_displacement``, ``point_dead_load [speed, time, point]`` m at fixed ``x``;
  NaN where the train is farther than ``point_margin`` from the point (not computed);
- ``snapshot``, ``snapshot_dead_load [speed, snapshot_time, layer, x]`` m;
- ``receptance_real``, ``receptance_imag [speed, frequency]`` m/N when requested.

The time histories are approximations: a discrete inverse transform on a window and grid
chosen for ``tolerance`` (the accuracy this buys is stated in ``runtime/passage/simulation.py``;
harmonic irregularities: exact steady state).  The receptance is exact to about 1e-12 (residues).
"""

from __future__ import annotations

# the study (planning and computing), its Datasets and its files live in their own modules;
# their names stay importable from here
from fourtrack.study.datasets import (  # noqa: F401
    CONVENTIONS,
    Step,
    dumps,
    parameter_attrs,
    parameters_json,
    passage_dataset,
    passage_json,
    receptance_dataset,
    receptance_json,
    stationary_dataset,
    stationary_json,
)
from fourtrack.study.files import save_csv, staged_output, write_csv, write_netcdf  # noqa: F401
from fourtrack.study.plan import (  # noqa: F401
    StudyPlan,
    common_time,
    output_window,
    plan_passages,
    run,
)
