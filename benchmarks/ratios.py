"""Print the side-by-side table of an asv run: every benchmark's time, and the ratio of each
fourtrack row to its baseline (from the same run).  ``python benchmarks/ratios.py
[RESULTS.json]``; by default the newest result file under ``.asv/results``."""

from __future__ import annotations

import itertools
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: (fourtrack row, baseline row, factor applied to the baseline, what the factor is)
PAIRS = [
    ("bench_contact.WheelFlatExample.time_run_hertz_wheel_flat",
     "bench_contact.WheelFlatExample.time_run_linear_wheel_flat", 1.0,
     "the linear run over the Hertz run (target: at least 1/3)"),
    ("bench_contact.FiniteElementBaseline.time_hertz_rail_quarter_car_flat_30_m_s",
     "bench_contact.FiniteElementBaseline.time_baseline_fe_rail_quarter_car_flat_30_m_s", 1.0,
     "a finite-element rail in time, the same case and accuracy"),
    ("bench_sleepers.Rest.time_fourtrack_rest_receptance_4096_two_positions",
     "bench_sleepers.RestFiniteElement.track_baseline_finite_element_240_bays_scaled_to_4096",
     1.0, "finite elements timed on 8 frequencies, scaled to 4096"),
    ("bench_sleepers.Passing.time_fourtrack_sleeper_passing_bogie_80_m_s",
     "bench_sleepers.PassingFiniteElement.track_baseline_finite_element_bogie_16_bays_80_m_s",
     1.0, "a time-domain finite-element rail carrying the bogie, 16 bays (about 1 %)"),
    ("bench_sleepers.DipPassage.time_fourtrack_bogie_over_2_m_dip_80_m_s_on_sleepers",
     "bench_sleepers.DipPassage.track_baseline_finite_element_bogie_over_2_m_dip_44_bays",
     1.0, "the finite-element rail over the same dip, 44 bays (1.5-1.8 % from it)"),
    ("bench_sleepers.Moving.time_fourtrack_moving_harmonics_4096_at_30_m_s",
     "bench_sleepers.Moving.time_baseline_quadrature_moving_harmonics_4096_at_30_m_s", 1.0,
     "the wavenumber quadrature alone, the same tolerance"),
    ("bench_sleepers.Moving.time_fourtrack_moving_harmonics_4096_at_30_m_s",
     "bench_sleepers.MovingFiniteElement."
     "track_baseline_finite_element_moving_harmonic_one_frequency_scaled_to_4096", 1.0,
     "the time-domain finite-element rail, one frequency scaled to 4096 (W_0 within 6e-3)"),
    ("bench_sleepers.Moving.time_fourtrack_moving_load_32_positions_and_profile_one_speed",
     "bench_sleepers.MovingFiniteElement.track_baseline_finite_element_moving_constant_load_one_speed",
     1.0, "the time-domain finite-element rail, the positions under the load only (1.5e-4)"),
    ("bench_receptance.Receptance.time_fourtrack_residues",
     "bench_receptance.Receptance.time_baseline_eigvals", 1.0, ""),
    ("bench_receptance.Receptance.time_fourtrack_residues",
     "bench_receptance.Receptance.time_baseline_quad_vec_1e_9", 1.0, ""),
    ("bench_receptance.Receptance.time_fourtrack_residues",
     "bench_receptance.ReceptanceQuadPerFrequency.track_baseline_quad_default_scaled_to_4096",
     1.0, "quad timed on 20 frequencies, scaled to 4096"),
    ("bench_receptance.Receptance.time_fourtrack_residues",
     "bench_receptance.ReceptanceQuadPerFrequency.track_baseline_quad_1e_10_scaled_to_4096",
     1.0, "quad timed on 20 frequencies, scaled to 4096"),
    ("bench_receptance.Receptance.time_fourtrack_quadrature",
     "bench_receptance.Receptance.time_baseline_quad_vec_1e_9", 1.0, ""),
    ("bench_rest.Fit.time_fit(exact)", "bench_rest.Fit.time_fit(2-point)", 1.0,
     "finite-difference Jacobian"),
    ("bench_ground.Stiffness.time_fourtrack_ground_stiffness_512x64",
     "bench_ground.Stiffness.time_baseline_ground_stiffness_quad_vec_4_points", 512 * 64 / 4,
     "adaptive rule on 4 points, scaled to the 32768 points"),
    ("bench_ground.Passage.time_fourtrack_ground_passage_bogie_dip_70",
     "bench_ground.Passage.time_baseline_ground_green_direct_Kg_per_frequency", 797.0,
     "one frequency with K_g afresh, x the passage's 797 Green's function nodes"),
    ("bench_passage.Fig7Passage.time_simulate(fixed-point-x0, 0.0001)",
     "bench_passage.Fig7Passage.time_simulate(no-point, 0.0001)", 1.0,
     "the fixed point's cost (target: at most 3x)"),
    ("bench_passage.Fig7Passage.time_simulate(fixed-point-x0, 1e-06)",
     "bench_passage.Fig7Passage.time_simulate(no-point, 1e-06)", 1.0,
     "the fixed point's cost at 1e-6 (target: at most 3x)"),
] + [(f"bench_passage.Trains.time_simulate({c}, False)",
       f"bench_more.BigTrains.track_seconds({c}-car{'s' if c > 1 else ''}-dense)", 1.0,
       "the dense m x m solve of the whole train") for c in (1, 2, 8)]


def rows(path: Path) -> dict[str, float]:
    """``name(params)`` -> the benchmark's result (the median of its samples, as asv keeps
    it); None where it failed."""
    data = json.loads(path.read_text())
    columns = data.get("result_columns", ["result", "params"])
    out = {}
    for name, entry in data["results"].items():
        entry = dict(zip(columns, entry, strict=False)) if isinstance(entry, list) else entry
        results, params = entry.get("result"), entry.get("params") or []
        if not isinstance(results, list):
            results = [results]
        combos = list(itertools.product(*params)) if params else [()]
        for combo, value in zip(combos, results, strict=False):
            key = name + (f"({', '.join(str(c).strip(chr(39)) for c in combo)})" if combo else "")
            out[key] = value
    return out


def newest() -> Path:
    files = [p for p in (ROOT / ".asv" / "results").rglob("*.json") if p.name != "machine.json"]
    if not files:
        sys.exit("no asv results: run `bash scripts/bench` first")
    return max(files, key=lambda p: p.stat().st_mtime)


def main(argv: list[str]) -> int:
    path = Path(argv[0]) if argv else newest()
    r = rows(path)
    print(f"# {path.relative_to(ROOT) if path.is_relative_to(ROOT) else path}")
    width = max(len(k) for k in r)
    for k in sorted(r):
        v = r[k]
        print(f"{k:<{width}}  {'failed' if v is None else f'{v:10.4g}'}")
    print("\n# ratios (baseline / fourtrack: > 1 means fourtrack is faster)")
    for ours, base, factor, note in PAIRS:
        a, b = r.get(ours), r.get(base)
        if a is None or b is None:
            print(f"{ours}  vs  {base}: not in this run")
            continue
        print(f"{ours}\n    vs {base}: {b * factor / a:10.3g}x" + (f"  ({note})" if note else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
