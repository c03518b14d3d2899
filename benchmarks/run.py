"""fourtrack against the methods a user would otherwise use, timed side by side in one run.

    .venv/bin/python benchmarks/run.py            # everything (several minutes)
    .venv/bin/python benchmarks/run.py --quick    # rows 1 and 2, quad on a small subsample
    .venv/bin/python benchmarks/run.py --json     # the rows as a JSON list
    .venv/bin/python benchmarks/run.py --only trains --only fig7   # some sections

Each row: median, min and max of several runs (wall time, ``time.perf_counter``), the
largest relative error against a reference where one applies, the number of frequencies.
fourtrack's rows are named ``fourtrack-...``, the baselines ``baseline-...``.  Nothing here
is asserted; the README quotes the output with the machine it ran on.

1. ``alpha(Omega, v)`` of ``slab_track`` (Table 1), 4096 frequencies 0-2 kHz, v = 80 m/s:
   fourtrack's residues; straightforward residues (``numpy.linalg.eigvals`` on the stacked
   companion matrices); ``scipy.integrate.quad`` per frequency (real and imaginary parts) at
   its defaults and at ``epsabs=0, epsrel=1e-10``, timed on a subsample and scaled to 4096
   (the row says so); ``scipy.integrate.quad_vec`` over all frequencies at ``epsrel=1e-9``;
   fourtrack's own adaptive quadrature.  Errors against 30-digit mpmath at 20 frequencies
   including the two receptance peaks.
2. Whole trains at the defaults, end to end (``simulate``, each in a new process for its own
   peak memory): 1, 2, 8, 32 cars (4 to 128 wheelsets) over a 2 m dip at 80 m/s, with and
   without a fixed point, the growth exponent of time per wheelset, the dense m x m solve
   (the previous method) beside them, 2 cars at tol 1e-6, and 100 four-axle wagons; the
   1-car rows at 1e-4 and 1e-6 with their force error against tol 1e-8.
3. The paper's Fig. 7 scenario end to end (fixed point and snapshot included, default
   tolerance), warm (in process) and cold (a new process).
4. Import time of ``fourtrack.runtime`` and of the CLI (no sympy).
5. Scaling with the number of frequencies (1k-64k) and of layers (1-3 in the catalog).
6. Deep stacks: generation and receptance for 4, 8, 16 layers.
7. Sweeps (``--only sweeps``): 10,000 receptance designs with 2 and 1 Dask workers and in
   process, the overhead of one Dask task, a 200-point passage sweep with its peak memory
   per worker.
8. The track at rest (``--only rest``): the receptance with its 12 exact parameter
   derivatives against the receptance alone, a 4-parameter fit with exact and with
   finite-difference Jacobians, the EN 15461 decay rate.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

from fourtrack.runtime.excitation.irregularity import CosineDip
from fourtrack.runtime.passage.simulation import simulate
from fourtrack.runtime.track import receptance as rec
from fourtrack.runtime.track import stack
from fourtrack.runtime.track.track import Track
from fourtrack.runtime.vehicle.train import Train, Vehicle

V = 80.0
N_FREQ = 4096
ROWS: list[dict] = []


def timed(fn, repeat: int, warm: bool = True) -> tuple[list[float], object]:
    """Wall times of ``repeat`` calls after one untimed warm-up call (unless ``warm=False``,
    for the slow baselines)."""
    times, out = [], fn() if warm else None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return times, out


def row(name: str, times: list[float], n_freq: int | None, err: float | None = None,
        scale: float = 1.0, note: str = "") -> dict:
    r = {"name": name, "median_s": statistics.median(times) * scale,
         "min_s": min(times) * scale, "max_s": max(times) * scale,
         "max_rel_err": None if err is None else float(err), "n_frequencies": n_freq,
         "note": note}
    ROWS.append(r)
    return r


# -- row 1: the receptance ------------------------------------------------------------------

def kernel(track: Track, Omega: np.ndarray, v: float):
    num, den = stack.polynomial_coefficients(track.module, Omega, float(v), track.params)
    return num[0], den


def baseline_eigvals(track: Track, Omega: np.ndarray, v: float) -> np.ndarray:
    """The straightforward residue method: companion eigenvalues per frequency, residues."""
    num, den = kernel(track, Omega, v)
    den = den[:, int(np.argmax(np.any(den != 0, axis=0))):]
    n = den.shape[1] - 1
    comp = np.zeros((Omega.size, n, n), dtype=complex)
    comp[:, 0, :] = -den[:, 1:] / den[:, :1]
    comp[:, np.arange(1, n), np.arange(n - 1)] = 1.0
    roots = np.linalg.eigvals(comp)
    dden = den[:, :-1] * np.arange(n, 0, -1)
    pv = np.zeros_like(roots)
    dv = np.zeros_like(roots)
    num = num[:, -(n + 1):] if num.shape[1] > n + 1 else num
    for c in num.T:
        pv = pv * roots + c[:, None]
    for c in dden.T:
        dv = dv * roots + c[:, None]
    # contour closed in the upper half-plane (xi = 0): G = i sum of the upper residues
    return 1j * np.sum(np.where(roots.imag > 0, pv / dv, 0), axis=1)


def quad_integrand(track: Track, Om: float, v: float):
    num, den = kernel(track, np.array([Om]), v)
    nc, dc = num[0], den[0]

    def f(k):
        return np.polyval(nc, k) / np.polyval(dc, k) / (2 * np.pi)
    return f


def baseline_quad(track: Track, Omega: np.ndarray, v: float, **tol) -> np.ndarray:
    from scipy import integrate

    out = np.empty(Omega.size, dtype=complex)
    for i, Om in enumerate(Omega):
        f = quad_integrand(track, Om, v)
        re = integrate.quad(lambda k, f=f: f(k).real, -np.inf, np.inf, limit=200, **tol)[0]
        im = integrate.quad(lambda k, f=f: f(k).imag, -np.inf, np.inf, limit=200, **tol)[0]
        out[i] = re + 1j * im
    return out


def baseline_quad_vec(track: Track, Omega: np.ndarray, v: float) -> np.ndarray:
    from scipy import integrate

    num, den = kernel(track, Omega, v)

    def f(k):
        p = np.zeros(Omega.size, dtype=complex)
        q = np.zeros(Omega.size, dtype=complex)
        for c in num.T:
            p = p * k + c
        for c in den.T:
            q = q * k + c
        g = p / q / (2 * np.pi)
        return np.concatenate([g.real, g.imag])

    val, _ = integrate.quad_vec(f, -np.inf, np.inf, epsrel=1e-9, epsabs=0, norm="max",
                                limit=10_000)
    return val[:Omega.size] + 1j * val[Omega.size:]


def mpmath_reference(track: Track, Omega: np.ndarray, v: float) -> np.ndarray:
    """30-digit tanh-sinh quadrature with the poles' real parts as breakpoints."""
    import mpmath as mp

    out = []
    with mp.workdps(30):
        for Om in Omega:
            num, den = kernel(track, np.array([Om]), v)
            nc = [mp.mpc(complex(c)) for c in num[0]]
            dc = [mp.mpc(complex(c)) for c in np.trim_zeros(den[0], "f")]
            poles = mp.polyroots(dc, maxsteps=200, extraprec=200)
            pts = sorted({float(mp.re(p)) for p in poles} | {0.0})
            val = mp.quad(lambda k, nc=nc, dc=dc: mp.polyval(nc, k) / mp.polyval(dc, k),
                          [-mp.inf, *pts, mp.inf], maxdegree=10)
            out.append(complex(val) / (2 * np.pi))
    return np.array(out)


def relerr(got: np.ndarray, ref: np.ndarray) -> float:
    return float(np.max(np.abs(got - ref) / np.abs(ref)))


def bench_receptance(quick: bool) -> None:
    track = Track.from_catalog("slab_track", "slab_track_paper")
    f = np.linspace(0.0, 2000.0, N_FREQ)
    Om = 2 * np.pi * f
    # sample frequencies for the errors: 18 spread over the band plus the two peaks
    mag = np.abs(track.receptance(Om, V))
    peaks = np.nonzero((mag[1:-1] > mag[:-2]) & (mag[1:-1] > mag[2:]))[0] + 1
    sample = np.unique(np.r_[np.linspace(0, N_FREQ - 1, 18).astype(int), peaks[:2]])
    ref = mpmath_reference(track, Om[sample], V)
    repeat = 9 if quick else 15

    times, got = timed(lambda: track.receptance(Om, V), repeat)
    row("fourtrack-receptance-residues", times, N_FREQ, relerr(got[sample], ref))
    times, got = timed(lambda: baseline_eigvals(track, Om, V), repeat)
    row("baseline-receptance-eigvals", times, N_FREQ, relerr(got[sample], ref))

    sub = sample[:: 4 if quick else 1]
    scale = N_FREQ / sub.size
    note = f"timed on {sub.size} frequencies, scaled x{scale:.0f} to {N_FREQ}"
    times, got = timed(lambda: baseline_quad(track, Om[sub], V), 1 if quick else 3, False)
    row("baseline-receptance-quad-default", times, N_FREQ,
        relerr(got, ref[:: 4 if quick else 1]), scale, note)
    times, got = timed(lambda: baseline_quad(track, Om[sub], V, epsabs=0, epsrel=1e-10),
                       1 if quick else 3, False)
    row("baseline-receptance-quad-1e-10", times, N_FREQ,
        relerr(got, ref[:: 4 if quick else 1]), scale, note)
    if quick:
        return
    times, got = timed(lambda: baseline_quad_vec(track, Om, V), 1, False)
    row("baseline-receptance-quad_vec-1e-9", times, N_FREQ, relerr(got[sample], ref))
    times, got = timed(lambda: rec.greens_function_quad(track.module, track.params, 0.0,
                                                         Om, V), 1, False)
    row("fourtrack-receptance-quadrature", times, N_FREQ, relerr(got[sample], ref))


# -- row 2: trains ----------------------------------------------------------------------------

TRAIN_RUN = """
import json, resource, sys, time
import numpy as np
from fourtrack.runtime.excitation.irregularity import CosineDip
from fourtrack.runtime.passage.simulation import choose_grid, passage_memory, simulate
from fourtrack.runtime.track.track import Track
from fourtrack.runtime.vehicle.train import Train, Vehicle
cars, spacing, tol, point, method = (int(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]),
                                     sys.argv[4] == "1", sys.argv[5])
# a 4-axle wagon: pivots 10 m apart, wheelbase 1.8 m, the pitch inertia of a 15 m body
over = {} if spacing == 26.4 else {"L": 5.0, "a": 0.9, "I_c": 20300.0 * 15.0**2 / 12}
track = Track.from_catalog("slab_track", "slab_track_paper")
train = Train(tuple(Vehicle.from_catalog("car_10dof", "car_10dof_paper_table3", spacing * i,
                                         overrides=over) for i in range(cars)))
dip = CosineDip(1.0, 2.0, 1e-3)
points = [1.0] if point else []
grid = choose_grid(train, 80.0, dip, tol)
estimate = passage_memory(track, train, grid, len(points))
t = time.perf_counter()
if method == "dense":
    import fourtrack.runtime.passage.interaction as I
    solve = I.contact_response
    I.contact_response = lambda *a, **k: solve(*a, **k, method="dense")
    import fourtrack.runtime.passage.simulation as S
    S.contact_response = I.contact_response
try:
    sim = simulate(track, train, 80.0, dip, tol=tol, points=points)
    status = "ok"
except ValueError as exc:
    status = str(exc)[:160]
elapsed = time.perf_counter() - t
try:   # the high-water mark of this process image (ru_maxrss may be the parent's after fork)
    peak = [int(l.split()[1]) * 1024 for l in open("/proc/self/status")
            if l.startswith("VmHWM")][0]
except OSError:
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
print(json.dumps({"time": elapsed, "peak": peak, "estimate": estimate, "n": grid.n,
                  "status": status}))
"""


def train_run(cars: int, tol: float, point: bool = False, method: str = "sweep",
              spacing: float = 26.4) -> dict:
    """One passage in a fresh process (so that its peak memory is its own)."""
    out = subprocess.run([sys.executable, "-c", TRAIN_RUN, str(cars), str(spacing), str(tol),
                          "1" if point else "0", method], capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout)


def train_errors(cars: int) -> dict[float, float]:
    """Largest contact-force error of ``cars`` catalog cars at tol 1e-4 and 1e-6 (relative to
    the peak) against the same passage at tol 1e-8, at every sample of each grid inside the
    reference's window: the reference's trigonometric interpolant evaluated there by a
    chirp-z transform (equispaced frequencies to equispaced times)."""
    from scipy.signal import czt

    track = Track.from_catalog("slab_track", "slab_track_paper")
    train = Train(tuple(Vehicle.from_catalog("car_10dof", "car_10dof_paper_table3", 26.4 * i)
                        for i in range(cars)))
    dip = CosineDip(1.0, 2.0, 1e-3)
    ref = simulate(track, train, 80.0, dip, tol=1e-8)
    g, Om, X = ref.grid, ref.response.Omega.real, ref.response.force
    c = np.full(Om.size, 2.0)
    c[0] = 1.0
    if g.n % 2 == 0:
        c[-1] = 1.0
    out = {}
    for tol in (1e-4, 1e-6):
        sim = simulate(track, train, 80.0, dip, tol=tol)
        inside = np.nonzero((sim.time >= ref.time[0]) & (sim.time <= ref.time[-1]))[0]
        t = sim.time[inside]
        x = (c * np.exp(1j * Om * t[0]))[:, None] * X
        step = np.exp(1j * (Om[1] - Om[0]) * sim.grid.dt)
        F = czt(x, m=t.size, w=step, a=1.0, axis=0).real
        F *= (np.exp(g.decay * t) / g.duration)[:, None]
        out[tol] = float(np.abs(sim.contact_force[inside] - F).max() / np.abs(F).max())
    return out


def bench_trains(quick: bool) -> None:
    """Whole trains of the catalog car (Table 3 bogies, cars 26.4 m apart) at 80 m/s over a
    2 m, 1 mm dip on slab_track, ``simulate`` at its defaults, end to end, each in a new
    process: wall time, peak memory and the memory plan's estimate.  Beside them the dense
    m x m solve (the previous method) on the same grids, and a freight train."""
    sizes = (1, 2, 8) if quick else (1, 2, 8, 32)
    per_wheel = {}
    errors = {1e-4: None, 1e-6: None} if quick else train_errors(1)
    for cars in sizes:
        for point in (False, True):
            r = train_run(cars, 1e-4, point)
            name = f"fourtrack-train-{4 * cars}-wheelsets" + ("-with-fixed-point" if point else "")
            row(name, [r["time"]], r["n"] // 2 + 1,
                errors[1e-4] if cars == 1 and not point else None,
                note=f"peak {r['peak'] / 2**30:.2f} GiB, estimate {r['estimate'] / 2**30:.2f} "
                     f"GiB, {r['status']}")
            if not point:
                per_wheel[4 * cars] = r["time"]
    m = sorted(per_wheel)
    if len(m) > 2:
        slope = np.polyfit(np.log(m[1:]), np.log([per_wheel[k] for k in m[1:]]), 1)[0]
        ROWS.append({"name": "fourtrack-train-growth-exponent", "median_s": float(slope),
                     "min_s": float(slope), "max_s": float(slope), "max_rel_err": None,
                     "n_frequencies": None,
                     "note": f"d log(time) / d log(wheelsets) over {m[1:]} wheelsets"})
    for cars in (1, 2, 8):
        r = train_run(cars, 1e-4, method="dense")
        row(f"baseline-train-{4 * cars}-wheelsets-dense-solve", [r["time"]], r["n"] // 2 + 1,
            note=f"peak {r['peak'] / 2**30:.2f} GiB")
    r = train_run(1, 1e-6)
    row("fourtrack-train-4-wheelsets-tol-1e-6", [r["time"]], r["n"] // 2 + 1, errors[1e-6],
        note=f"peak {r['peak'] / 2**30:.2f} GiB")
    r = train_run(2, 1e-6)
    row("fourtrack-train-8-wheelsets-tol-1e-6", [r["time"]], r["n"] // 2 + 1,
        note=f"peak {r['peak'] / 2**30:.2f} GiB")
    if not quick:
        r = train_run(100, 1e-4, spacing=15.0)
        row("fourtrack-train-400-wheelsets-freight", [r["time"]], r["n"] // 2 + 1,
            note=f"100 wagons 15 m apart (pivots 10 m, I_c of a 15 m body); peak {r['peak'] / 2**30:.2f} GiB, estimate "
                 f"{r['estimate'] / 2**30:.2f} GiB, {r['status']}")


# -- rows 3-5 ---------------------------------------------------------------------------------

def subprocess_time(code: str, repeat: int) -> list[float]:
    out = []
    for _ in range(repeat):
        res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             check=True)
        out.append(float(res.stdout.split()[-1]))
    return out


def bench_fig7() -> None:
    from fourtrack.study import paper, results
    from fourtrack.study.scenario import scenario_from_dict

    text = paper.SCENARIOS[7]
    sc = scenario_from_dict(tomllib.loads(text), source="fig7.toml", text=text)
    times, _ = timed(lambda: results.run(sc), 5)
    row("fourtrack-fig7-end-to-end-warm", times, None, note="scenario in, Dataset out")
    path = Path("/tmp/fourtrack-bench-fig7.toml")
    path.write_text(text)
    exe = Path(sys.executable).with_name("fourtrack")
    cold = []
    for _ in range(3):
        t = time.perf_counter()
        subprocess.run([str(exe), "run", str(path), "--format", "json"], check=True,
                       capture_output=True)
        cold.append(time.perf_counter() - t)
    row("fourtrack-fig7-end-to-end-cold", cold, None, note="new process: fourtrack run --format json")


def bench_imports() -> None:
    code = ("import time, sys; t = time.perf_counter(); import fourtrack.runtime.passage.simulation, "
            "fourtrack.runtime.track.track; d = time.perf_counter() - t; "
            "assert 'sympy' not in sys.modules; print(d)")
    row("fourtrack-import-runtime", subprocess_time(code, 5), None,
        note="import fourtrack.runtime.passage.simulation and .track in a new process")
    code = ("import time, sys; t = time.perf_counter(); import fourtrack.cli.app; "
            "fourtrack.cli.app.build_parser(); d = time.perf_counter() - t; "
            "assert 'sympy' not in sys.modules; print(d)")
    row("fourtrack-import-cli", subprocess_time(code, 5), None,
        note="import fourtrack.cli and build its parser")


def bench_scaling() -> None:
    track = Track.from_catalog("slab_track", "slab_track_paper")
    for n in (1024, 4096, 16384, 65536):
        Om = 2 * np.pi * np.linspace(0.0, 2000.0, n)
        times, _ = timed(lambda Om=Om: track.receptance(Om, V), 5)
        row(f"fourtrack-scaling-frequencies-{n}", times, n)
    Om = 2 * np.pi * np.linspace(0.0, 2000.0, N_FREQ)
    ballasted = {"EI_rail": 6.42e6, "GA_rail": 2.5e8, "rhoA_rail": 60.0, "rhoI_rail": 0.24,
                 "k_pad": 5.8e8, "c_pad": 4.0e4, "rhoA_sleeper": 233.0,
                 "k_ballast_bed": 2.0e8, "c_ballast_bed": 8.0e4, "rhoA_ballast": 500.0,
                 "k_subgrade": 1.3e8, "c_subgrade": 6.0e4}
    for layers, (model, pset) in ((1, ("rail_timoshenko", "rail_timoshenko_paper")),
                                  (2, ("slab_track", "slab_track_paper")),
                                  (3, ("ballasted_track", ballasted))):
        tr = Track.from_catalog(model, pset)
        times, _ = timed(lambda tr=tr: tr.poles(Om, V), 5)
        row(f"fourtrack-scaling-layers-{layers}-{model}", times, N_FREQ,
            note="all layers' residues")


def deep_declaration(n: int) -> str:
    """N Timoshenko layers on N Kelvin-Voigt supports (the issue's deep-stack benchmark)."""
    layers = ",\n".join(f'  {{ name = "l{i}", kind = "timoshenko" }}' for i in range(n))
    supports = ",\n".join(f'  {{ name = "s{i}" }}' for i in range(n))
    return f'name = "deep{n}"\nlayers = [\n{layers}\n]\nsupports = [\n{supports}\n]\n'


def deep_params(n: int) -> dict[str, float]:
    """Table 1's rail and slab, then layers of decreasing stiffness and mass (test values)."""
    rail = {"EI": 6.405e6, "GA": 2.62e8, "rhoA": 59.982, "rhoI": 0.2379}
    slab = {"EI": 2.799e8, "GA": 7.29e9, "rhoA": 1680.0, "rhoI": 22.392}
    p = {}
    for i in range(n):
        base, f = (rail, 1.0) if i == 0 else (slab, 0.6 ** max(0, i - 1))
        p.update({f"{name}_l{i}": val * f for name, val in base.items()})
        p[f"k_s{i}"] = 3.3e7 if i == 0 else 6.6e7 * (1 + i)
        p[f"c_s{i}"] = 5.0e3 if i == 0 else 3.0e4
    return p


def bench_deep() -> None:
    """Generation (a new process: `fourtrack generate DECL --out DIR`) and receptance of deep
    stacks; the 4-layer catalog track `slab_track_hbl` on its preset."""
    import tempfile

    from fourtrack.runtime.catalog.models import load_track

    Om = 2 * np.pi * np.linspace(0.0, 2000.0, N_FREQ)
    exe = Path(sys.executable).with_name("fourtrack")
    with tempfile.TemporaryDirectory() as tmp:
        for n in (4, 8, 16):
            decl = Path(tmp) / f"deep{n}.toml"
            decl.write_text(deep_declaration(n))
            times = []
            for _ in range(3):
                t0 = time.perf_counter()
                subprocess.run([str(exe), "generate", str(decl), "--out", tmp], check=True,
                               capture_output=True)
                times.append(time.perf_counter() - t0)
            module = Path(tmp) / f"deep{n}.py"
            row(f"fourtrack-generate-layers-{n}", times, None,
                note=f"new process; module {module.stat().st_size / 1024:.0f} kB")
            mod = load_track(module, trusted=True)
            p = deep_params(n)
            times, _ = timed(lambda mod=mod, p=p: rec.receptance(mod, p, Om, V), 3)
            row(f"fourtrack-receptance-layers-{n}", times, N_FREQ, note="residues, 80 m/s")
    hbl = Track.from_catalog("slab_track_hbl", "slab_track_hbl_german")
    times, _ = timed(lambda: hbl.receptance(Om, V), 5)
    row("fourtrack-receptance-slab_track_hbl", times, N_FREQ, note="catalog, 4 layers")


# -- sweeps -----------------------------------------------------------------------------------

RECEPTANCE_SWEEP = """
[base.track]
model = "slab_track"
parameters = "slab_track_paper"
[[base.vehicles]]
model = "bogie_5dof"
parameters = "bogie_5dof_paper"
[base.motion]
speed = 0.0
[base.output]
receptance = [0.0, 2000.0, {n_freq}]

[random]
samples = {samples}
method = "lhs"
seed = 1
[[random.parameters]]
key = "track.overrides.k_pad"
range = [1.5e7, 1.5e8]
[[random.parameters]]
key = "track.overrides.c_pad"
range = [2.0e3, 2.0e4]

[output]
metrics = ["peak_receptance", "peak_receptance_frequency"]
{batch}
"""

PASSAGE_SWEEP = """
[base.track]
model = "slab_track"
parameters = "slab_track_paper"
[[base.vehicles]]
model = "bogie_5dof"
parameters = "bogie_5dof_paper"
[base.motion]
speed = 80.0
[base.irregularity]
type = "cosine_dip"
start = -1.0
length = 2.0
depth = 1.0e-3
[[axes]]
key = "motion.speed"
values = {speeds}
[[axes]]
key = "track.overrides.k_pad"
values = {k_pads}
[output]
metrics = ["peak_contact_force", "min_contact_force", "rms_contact_force",
           "max_rail_displacement", "max_slab_displacement"]
"""


def sweep_time(text: str, workers: int, folder: Path) -> tuple[float, int, dict]:
    """Wall time of a whole sweep (load, validate, run, assemble) and its peak memory per
    worker process (bytes)."""
    from fourtrack.sweeps.file import load_sweep
    from fourtrack.sweeps.run import run
    from fourtrack.sweeps.store import SweepStore, default_batch

    path = folder / f"sweep-{len(list(folder.iterdir()))}.toml"
    path.write_text(text)
    t = time.perf_counter()
    sw = load_sweep(path)
    store = SweepStore(folder / (path.stem + "-store"), sw,
                       sw.batch or default_batch(sw.n_points, max(workers, 1)))
    peaks = run(sw, store, workers)
    ds = store.dataset()
    elapsed = time.perf_counter() - t
    failed = int(sum(bool(m) for m in ds.failure.values.reshape(-1)))
    return elapsed, sw.n_points, {"peaks": peaks, "failed": failed}


def bench_sweeps(quick: bool) -> None:
    """Receptance designs (4096 frequencies, pad stiffness and damping by Latin hypercube)
    with 2 and 1 Dask workers and in this process; the per-task overhead of Dask with a
    near-empty point; a 200-point passage sweep (bogie over a dip, speed x pad stiffness)."""
    import tempfile

    n = 1000 if quick else 10_000
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        text = RECEPTANCE_SWEEP.format(n_freq=4096, samples=n, batch="")
        times = {}
        for workers in (2, 1, 0):
            elapsed, points, info = sweep_time(text, workers, folder)
            times[workers] = elapsed
            label = f"{workers} Dask workers" if workers else "in this process, no Dask"
            row(f"fourtrack-sweep-receptance-{n}-designs-w{workers}", [elapsed], 4096,
                note=f"{label}; {points / elapsed:.0f} points/s; {info['failed']} failed")
        ROWS[-3]["note"] += f"; speed-up over 1 worker {times[1] / times[2]:.2f}x"
        # the overhead of a task: near-empty points (2 frequencies on the Euler rail), one
        # point per task, on one worker against the same points in this process
        empty = (RECEPTANCE_SWEEP.format(n_freq=2, samples=400, batch="batch = 1")
                 .replace('"slab_track"', '"rail_euler"')
                 .replace('"slab_track_paper"', '"rail_euler_paper"')
                 .replace("k_pad", "k_support").replace("c_pad", "c_support"))
        two = empty.replace("samples = 400", "samples = 2")
        # differences of 400 and 2 points cancel the fixed costs (validation, cluster start)
        t_dask, m, _ = sweep_time(empty, 1, folder)
        t_dask2, _, _ = sweep_time(two, 1, folder)
        t_here, _, _ = sweep_time(empty, 0, folder)
        t_here2, _, _ = sweep_time(two, 0, folder)
        per_dask, per_here = (t_dask - t_dask2) / (m - 2), (t_here - t_here2) / (m - 2)
        row("fourtrack-sweep-task-overhead-1-point-per-task", [t_dask], 2,
            note=f"{m} near-empty points, 1 worker: {(per_dask - per_here) * 1e3:.1f} ms per "
                 f"task over the same points in this process ({per_here * 1e3:.1f} ms each); "
                 f"fixed cost of the cluster {t_dask2 - t_here2:.1f} s")
        speeds = np.linspace(40.0, 130.0, 10).tolist()
        k_pads = np.geomspace(1.5e7, 1.5e8, 20 if not quick else 4).tolist()
        text = PASSAGE_SWEEP.format(speeds=speeds, k_pads=k_pads)
        elapsed, points, info = sweep_time(text, 2, folder)
        peak = max(info["peaks"].values()) / 2**30
        row(f"fourtrack-sweep-passages-{points}-points-w2", [elapsed], None,
            note=f"bogie over a 2 m dip, speed x k_pad: {points / elapsed:.2f} points/s, peak "
                 f"{peak:.2f} GiB per worker; {info['failed']} failed")


# -- the track at rest: sensitivities, fitting, decay ------------------------------------------

def bench_rest(quick: bool) -> None:
    """Receptance with all 12 parameter derivatives against the receptance alone (4096
    frequencies, slab track); a 4-parameter fit to 200 frequencies with the exact Jacobian
    and with finite differences; the EN 15461 decay rate."""
    from fourtrack.runtime.inverse.fitting import fit_receptance
    from fourtrack.runtime.track.decay import decay_rate
    from fourtrack.runtime.track.sensitivities import receptance_gradient

    track = Track.from_catalog("slab_track", "slab_track_paper")
    Om = 2 * np.pi * np.linspace(0.0, 2000.0, N_FREQ)
    for v in (0.0, 80.0):
        t_alone, _ = timed(lambda v=v: track.receptance(Om, v), 7)
        t_grad, g = timed(lambda v=v: receptance_gradient(track, Om, v), 7)
        ratio = statistics.median(t_grad) / statistics.median(t_alone)
        row(f"fourtrack-receptance-v{v:g}-alone", t_alone, N_FREQ, note="slab_track")
        row(f"fourtrack-receptance-v{v:g}-with-12-derivatives", t_grad, N_FREQ,
            note=f"{len(g.names)} exact derivatives: {ratio:.2f}x the receptance alone")
    hbl = Track.from_catalog("slab_track_hbl", "slab_track_hbl_german")
    t_alone, _ = timed(lambda: hbl.receptance(Om, 80.0), 5)
    t_grad, g = timed(lambda: receptance_gradient(hbl, Om, 80.0), 5)
    row("fourtrack-receptance-hbl-v80-with-24-derivatives", t_grad, N_FREQ,
        note=f"4 layers, {len(g.names)} exact derivatives: "
             f"{statistics.median(t_grad) / statistics.median(t_alone):.2f}x its receptance")
    p = track.params
    start = Track.from_catalog("slab_track", "slab_track_paper", {
        "k_pad": 2 * p["k_pad"], "c_pad": p["c_pad"] / 2, "k_subgrade": 2 * p["k_subgrade"],
        "c_subgrade": p["c_subgrade"] / 2})
    f = np.geomspace(5.0, 2000.0, 200)
    rng = np.random.default_rng(1)
    measured = (track.receptance(2 * np.pi * f, 0.0) * 10 ** (rng.normal(0, 0.5, f.size) / 20)
                * np.exp(1j * np.deg2rad(rng.normal(0, 3.0, f.size))))
    free = ["k_pad", "c_pad", "k_subgrade", "c_subgrade"]
    for jac in ("exact", "2-point"):
        times, fit = timed(lambda jac=jac: fit_receptance(start, f, measured, free, jac), 3)
        worst = max(abs(fit.parameters[n] / p[n] - 1) for n in free)
        row(f"fourtrack-fit-4-parameters-200-frequencies-{jac}-jacobian", times, 200,
            note=f"{fit.n_evaluations} receptances + {fit.n_jacobians} Jacobians; worst "
                 f"parameter error {worst:.1%} (0.5 dB / 3 deg noise, start 2x off)")
    times, _ = timed(lambda: decay_rate(track), 5)
    row("fourtrack-decay-rate-en15461-18-bands", times, 18 * 16 * 24,
        note="24 positions x 16 frequencies per band")


def bench_ground(quick: bool) -> None:
    """The ground under the track (soil profile 3, the ballasted track of Mezher et al.): the
    strip stiffness K_g at 512 frequencies x 64 and x 256 wavenumbers (tabulated) against
    the adaptive quad_vec rule on a few of those points (scaled per point); the moving dead
    load at 10 speeds 20..120 m/s; the whole critical-speed study as the CLI runs it."""
    from fourtrack.runtime.ground import stiffness as ground
    from fourtrack.runtime.ground import track_on_ground as tog
    from fourtrack.runtime.ground.soil import load_soil
    from fourtrack.study import critical_speed

    soil = load_soil("mezher_profile_3")
    W = 2 * np.pi * np.linspace(0.1, 100.0, 512)
    for nk in (64, 256):
        K = np.geomspace(0.01, 20.0, nk)
        times, _ = timed(lambda K=K: ground.equivalent_stiffness(
            soil.layers, K[None, :], W[:, None], 3.0), 3, warm=False)
        row(f"fourtrack-ground-stiffness-512x{nk}", times, 512,
            note=f"{512 * nk} (k, omega) points, table + strip integrals")
    pick = np.array([0, 100, 300, 511])
    kq = np.geomspace(0.01, 20.0, 64)[[3, 20, 40, 60]]
    times, _ = timed(lambda: ground.equivalent_stiffness_quad(
        soil.layers, kq, W[pick], 3.0), 1, warm=False)
    row("baseline-ground-stiffness-quad_vec-per-point", times, 4, scale=0.25,
        note="adaptive rule, 1e-6, 4 points: time per point (x 32768 points for the 512x64)")
    track = Track.from_catalog("ballasted_track_ground", "ballasted_track_ground_mezher")
    tg = tog.TrackOnGround(track, soil, 3.0)
    speeds = np.linspace(20.0, 120.0, 10)
    times, a = timed(lambda: tog.amplification(
        tg, speeds, tog.SpeedGrid.build(tg, 20.0, 120.0)), 1, warm=False)
    row("fourtrack-ground-dead-load-10-speeds", times, None,
        note=f"amplification {a.min():.2f}..{a.max():.2f} (grid, table, 321 positions)")
    times, st = timed(lambda: critical_speed.study(track, soil, 3.0), 1, warm=False)
    row("fourtrack-critical-speed-study-profile-3", times, None,
        note=f"48 speeds 1..{st.speed_range[1]:.0f} m/s + refinement: peak "
             f"{st.critical_speeds[0]:.2f} m/s; dispersion {st.dispersion_critical_speed:.2f}")
    from fourtrack.study import ground_vibration
    from fourtrack.study.scenario import load_scenario

    scen = load_scenario(Path(__file__).parent.parent / "examples" / "soft_soil_passage.toml")
    times, res = timed(lambda: ground_vibration.study(scen), 1, warm=False)
    row("fourtrack-ground-vibration-3-distances-quasi-static", times, None,
        note=f"bogie at 70 m/s, {res[0].histories.t.size} samples at 0, 10, 20 m: static loads "
             "only (examples/soft_soil_passage.toml)")
    # the target: a bogie's passage over a dip, the ground at 3 distances, end to
    # end as `fourtrack ground-vibration` computes it (table, passage, dynamic forces'
    # vibration, static loads' vibration, levels)
    scen = load_scenario(Path(__file__).parent.parent / "examples" / "ground_vibration_dip.toml")
    times, res = timed(lambda: ground_vibration.study(scen), 1, warm=False)
    row("fourtrack-ground-vibration-bogie-dip-70-3-distances", times, None,
        note=f"10, 20, 50 m; peak velocity {np.abs(res[0].histories.velocity).max() * 1e3:.3g} "
             "mm/s (examples/ground_vibration_dip.toml; target <= 60 s)")
    # its baseline: the dynamic part by the lateral integral (ground.surface_response) at
    # every aligned (k, omega) point it needs, timed on 2000 of them
    from fourtrack.runtime.ground import dynamic as ground_dynamic
    from fourtrack.runtime.ground import moving_green
    from fourtrack.runtime.ground import passage as ground_passage

    ys = np.array([p[1] for p in scen.output.ground_points])
    grid = ground_passage.passage_grid(scen.train, 70.0, scen.irregularity)
    tg_s = tog.TrackOnGround(scen.track, scen.soil, scen.contact_width)
    plan = ground_dynamic._plan(tg_s, 70.0, grid, ys, ground_dynamic.F_TOP, tog.K_HI)
    needed = int(np.sum(plan.J + 1))            # u(k) = u(-k): the half line
    kk, ww = np.linspace(0.01, 5.0, 2000), np.linspace(1.0, 700.0, 2000)
    times, _ = timed(lambda: ground.surface_response(soil.layers, kk, ww, 3.0, ys), 1,
                     warm=False)
    row("baseline-ground-vibration-lateral-integral-per-point", times, 2000, scale=1 / 2000,
        note=f"time per (k, omega) point, 3 distances (x {needed:,} points for the row above)")
    ROWS[-1]["needed"] = needed
    # a passage over a dip on the ground, end to end: the stiffness table, the Green's
    # functions on their adaptive nodes, the contact solve on every FFT frequency
    from fourtrack.runtime.excitation.irregularity import CosineDip
    from fourtrack.runtime.vehicle.train import Train, Vehicle
    from fourtrack.study import results

    bogie = Train((Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper"),))
    dip = CosineDip(start=10.0, length=2.0, depth=1e-3)
    times, sim = timed(lambda: ground_passage.simulate(tg, bogie, 70.0, dip), 1, warm=False)
    nodes = moving_green.receptance_spline(
        tg, 70.0, sim.grid.Omega, ground_passage.separations(bogie.wheel_positions)[0],
        moving_green.stiffness_table(tg)).x.size
    row("fourtrack-ground-passage-bogie-dip-70", times, sim.grid.n // 2 + 1,
        note=f"profile 3, 2 m 1 mm dip, tol 1e-4: {sim.grid.n // 2 + 1} FFT frequencies, "
             f"{nodes} Green's function nodes, peak force "
             f"{np.abs(sim.contact_force).max() / 1e3:.1f} kN (table included)")
    table = moving_green.stiffness_table(tg)
    for cars in (1, 4):
        train = Train(tuple(Vehicle.from_catalog("car_10dof", "car_10dof_paper_table3", 25.0 * i)
                            for i in range(cars)))
        times, sim = timed(lambda train=train: ground_passage.simulate(
            tg, train, 70.0, dip, table=table), 1, warm=False)
        n_xi = ground_passage.separations(train.wheel_positions)[0].size
        row(f"fourtrack-ground-passage-{cars}-car{'s' if cars > 1 else ''}-dip-70", times,
            sim.grid.n // 2 + 1,
            note=f"{4 * cars} wheels, {n_xi} wheel distances (the table built once, outside)")
    scen = load_scenario(Path(__file__).parent.parent / "examples" / "soft_soil_dip.toml")
    times, _ = timed(lambda: results.run(scen, plan=results.plan_passages(scen)), 1,
                     warm=False)
    row("fourtrack-ground-run-soft-soil-dip-2-speeds", times, None,
        note="examples/soft_soil_dip.toml as `fourtrack run` computes it (40, 70 m/s)")
    # the baseline: the Green's functions at one frequency with the ground's stiffness
    # computed afresh at every wavenumber (Gauss-Legendre 8 on 360 geometric panels)
    xi = ground_passage.separations(bogie.wheel_positions)[0]

    def direct(Om=300.0, v=70.0):
        edges = np.unique(np.concatenate([[0.0], np.geomspace(1e-3, 40.0, 360), [Om / v]]))
        t, wt = np.polynomial.legendre.leggauss(8)
        half = 0.5 * np.diff(edges)[:, None]
        k = (0.5 * (edges[1:] + edges[:-1])[:, None] + half * t).ravel()
        wk = (half * wt).ravel()
        return sum((tg.kernel(k, Om - s * v * k) * wk) @ np.exp(1j * s * np.outer(k, xi))
                   for s in (1.0, -1.0)) / (2 * np.pi)

    times, ref = timed(direct, 1, warm=False)
    ours = moving_green.moving_receptance(tg, 70.0, [300.0], xi, table)[0, 0]
    row("baseline-ground-green-direct-Kg-per-frequency", times, 1,
        err=float(np.abs(ours - ref).max() / abs(ref[xi == 0][0])),
        note=f"1 frequency, K_g fresh at every node; err: the table's rule against it "
             f"(x {nodes} nodes for the passage above)")
    ROWS[-1]["nodes"] = nodes


def table(rows: list[dict]) -> str:
    lines = [f"{'name':<44}{'median (s)':>12}{'min':>10}{'max':>10}{'max rel err':>13}  note"]
    for r in rows:
        if r["median_s"] is None:
            lines.append(f"{r['name']:<44}{'':>45}  {r['note']}")
            continue
        err = "" if r["max_rel_err"] is None else f"{r['max_rel_err']:.1e}"
        lines.append(f"{r['name']:<44}{r['median_s']:>12.4g}{r['min_s']:>10.3g}"
                     f"{r['max_s']:>10.3g}{err:>13}  {r['note']}")
    return "\n".join(lines)


def ratios(rows: list[dict]) -> str:
    by = {r["name"]: r for r in rows}
    pairs = [(name, "fourtrack-receptance-residues") for name in (
        "baseline-receptance-eigvals", "baseline-receptance-quad-default",
        "baseline-receptance-quad-1e-10", "baseline-receptance-quad_vec-1e-9",
        "fourtrack-receptance-quadrature")]
    pairs += [(f"baseline-train-{m}-wheelsets-dense-solve", f"fourtrack-train-{m}-wheelsets")
              for m in (4, 8, 32)]
    if "baseline-ground-stiffness-quad_vec-per-point" in by and \
            "fourtrack-ground-stiffness-512x64" in by:
        per = by["baseline-ground-stiffness-quad_vec-per-point"]["median_s"] * 512 * 64
        out_g = per / by["fourtrack-ground-stiffness-512x64"]["median_s"]
        pairs_g = f"  baseline quad_vec x 32768 points / fourtrack-ground-stiffness-512x64 = " \
                  f"{out_g:,.1f}x"
    else:
        pairs_g = ""
    out = []
    for name, ours in pairs:
        if name in by and ours in by:
            out.append(f"  {name:<42} / {ours} = "
                       f"{by[name]['median_s'] / by[ours]['median_s']:,.1f}x")
    if pairs_g:
        out.append(pairs_g)
    if "baseline-ground-vibration-lateral-integral-per-point" in by and \
            "fourtrack-ground-vibration-bogie-dip-70-3-distances" in by:
        b = by["baseline-ground-vibration-lateral-integral-per-point"]
        out.append(f"  baseline lateral integral x {b['needed']:,} points / fourtrack-ground-"
                   f"vibration-bogie-dip-70-3-distances = {b['median_s'] * b['needed'] / by['fourtrack-ground-vibration-bogie-dip-70-3-distances']['median_s']:,.1f}x")
    if "baseline-ground-green-direct-Kg-per-frequency" in by and \
            "fourtrack-ground-passage-bogie-dip-70" in by:
        b = by["baseline-ground-green-direct-Kg-per-frequency"]
        out.append(f"  baseline direct K_g x {b['nodes']} nodes / fourtrack-ground-passage-"
                   f"bogie-dip-70 = {b['median_s'] * b['nodes'] / by['fourtrack-ground-passage-bogie-dip-70']['median_s']:,.1f}x")
    return "\n".join(out)


SECTIONS = {
    "receptance": (bench_receptance, True),
    "trains": (bench_trains, True),
    "fig7": (lambda quick: bench_fig7(), False),
    "imports": (lambda quick: bench_imports(), False),
    "scaling": (lambda quick: bench_scaling(), False),
    "deep": (lambda quick: bench_deep(), False),
    "sweeps": (bench_sweeps, False),
    "rest": (bench_rest, False),
    "ground": (bench_ground, False),
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="rows 1 and 2, quad subsampled")
    parser.add_argument("--json", action="store_true", help="print the rows as JSON")
    parser.add_argument("--only", choices=sorted(SECTIONS), action="append",
                        help="run only these sections (repeatable)")
    args = parser.parse_args(argv)
    for name, (run, in_quick) in SECTIONS.items():
        if (args.only is None and (in_quick or not args.quick)) or name in (args.only or ()):
            run(args.quick)
    if args.json:
        print(json.dumps(ROWS, indent=1))
        return 0
    print(f"# {platform.node()}: {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} cores, Python {platform.python_version()}, numpy {np.__version__}")
    print(table(ROWS))
    print("ratios (time of the baseline / time of fourtrack's row, same run):")
    print(ratios(ROWS))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
