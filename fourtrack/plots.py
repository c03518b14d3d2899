"""matplotlib figures of fourtrack results (PNG files; the Agg backend, no screen needed).

Every figure follows the README's conventions: displacements positive downward (drawn
downward: the displacement axes are inverted), contact forces positive downward on the rail.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

MAX_WHEEL_PANELS = 4


def save(fig, path: Path, tight: bool = False) -> Path:
    """Write ``fig`` to ``path`` (PNG, 120 dpi; ``tight``: tight layout first) and close it."""
    if tight:
        fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _magnitude_phase(f: np.ndarray, curves: dict[str, np.ndarray], path: Path, title: str,
                     what: str) -> Path:
    """Magnitude in dB re 1 m/N and phase (degrees) against log frequency, one line per
    curve."""
    fig, (ax_m, ax_p) = plt.subplots(2, 1, figsize=(7.5, 6.5), sharex=True,
                                     constrained_layout=True)
    for label, r in curves.items():
        ax_m.semilogx(f, 20 * np.log10(np.abs(r)), label=label)
        ax_p.semilogx(f, np.degrees(np.unwrap(np.angle(r))))
    ax_m.set_ylabel(f"{what} magnitude\n(dB re 1 m/N)")
    ax_p.set_ylabel(f"{what} phase (deg)")
    ax_p.set_xlabel("frequency (Hz)")
    for ax in (ax_m, ax_p):
        ax.grid(True, which="both", alpha=0.3)
    ax_m.legend(fontsize=8)
    ax_m.set_title(title)
    return save(fig, path)


def receptance_figure(ds: xr.Dataset, path: Path, title: str = "") -> Path:
    """Magnitude in dB re 1 m/N and phase (degrees) against log frequency, one line per speed."""
    rec = ds.receptance_real.values + 1j * ds.receptance_imag.values
    curves = {f"v = {v:g} m/s": r for v, r in zip(ds.speed.values, rec, strict=True)}
    return _magnitude_phase(ds.frequency.values, curves, path, title or (
        f"moving-contact rail receptance, {ds.attrs.get('track_model', '')}"), "receptance")


def _active_window(t: np.ndarray, force: np.ndarray, pad: float = 0.15) -> np.ndarray:
    """Samples where the contact forces exceed 1e-3 of their peak, padded on both sides."""
    a = np.abs(force).max(axis=1)
    on = np.nonzero(a > 1e-3 * a.max())[0] if a.max() > 0 else np.arange(t.size)
    t0, t1 = t[on[0]], t[on[-1]]
    span = max(t1 - t0, 10 * (t[1] - t[0]))
    return (t >= t0 - pad * span) & (t <= t1 + pad * span)


def passage_figure(ds: xr.Dataset, speed: float, path: Path, title: str = "") -> Path:
    """Contact forces; wheel displacements; rail at the contacts and at the fixed points;
    the irregularity under the wheels (first ``MAX_WHEEL_PANELS`` wheels drawn)."""
    d = ds.sel(speed=speed)
    t = d.time.values
    wavelength = ds.attrs.get("steady_state_wavelength_m")
    if wavelength:
        # a steady state: three periods show everything but the fixed points' histories
        sel = (t >= 0) & (t <= 3 * wavelength / speed)
    else:
        sel = _active_window(t, d.contact_force.values)
    t_all, t = t, t[sel]
    m = d.sizes["wheel"]
    shown = list(range(min(m, MAX_WHEEL_PANELS)))
    rows = 5 if wavelength and d.sizes["point"] else 4
    fig, axes = plt.subplots(rows, 1, figsize=(8, 2.1 * rows + 0.6), constrained_layout=True,
                             height_ratios=[1.2, 1.0, 1.0, 0.6, 1.0][:rows])
    axes[0].plot(t, d.contact_force.values[sel] / 1e3, lw=1)
    axes[0].set_ylabel("dynamic contact\nforce (kN)")
    if m <= 8:
        axes[0].legend([f"wheel {i + 1}" for i in range(m)], fontsize=8, ncol=min(m, 4))
    for i in shown:
        w = d.isel(wheel=i)
        line, = axes[1].plot(t, 1e3 * w.wheel_displacement.values[sel], label=f"wheel {i + 1}")
        axes[2].plot(t, 1e3 * w.rail_displacement.values[sel], color=line.get_color(),
                     label=f"at contact {i + 1} (x = v t - {float(w.wheel_position):g} m)")
        axes[3].plot(t, 1e3 * w.irregularity.values[sel], color=line.get_color(), lw=1,
                     label=f"under wheel {i + 1}")
    ax_p, sel_p = (axes[4], slice(None)) if rows == 5 else (axes[2], sel)
    for x in d.point.values:
        ax_p.plot(t_all[sel_p], 1e3 * d.point_displacement.sel(point=x).values[sel_p],
                  "-" if rows == 5 else "--", lw=0.8, label=f"at fixed x = {x:g} m")
    if rows == 5:
        ax_p.set_ylabel("rail at fixed\npoints (mm)\n(down positive)")
        ax_p.set_xlabel("time t (s): the whole passage")
        for ax in axes[1:4]:
            ax.sharex(axes[0])
    axes[1].set_ylabel("wheel\ndisplacement (mm)\n(down positive)")
    axes[2].set_ylabel("rail\ndisplacement (mm)\n(down positive)")
    axes[3].set_ylabel("irregularity\ndw (mm)\n(depression +)")
    for ax in axes[1:]:
        ax.invert_yaxis()
        ax.legend(fontsize=7, ncol=2 if len(shown) > 2 else 1)
    for ax in axes[:3]:
        ax.tick_params(labelbottom=False)
    axes[3].set_xlabel("time t (s); leading wheel at x = 0 at t = 0"
                       + ("; three periods of the steady state" if wavelength else ""))
    if not wavelength:
        for ax in axes[1:]:
            ax.sharex(axes[0])
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[0].set_title(title or f"passage at v = {speed:g} m/s")
    return save(fig, path)


def snapshot_figure(ds: xr.Dataset, speed: float, path: Path, title: str = "") -> Path:
    """Deflection of every layer along the track at each snapshot time: dynamic and total."""
    d = ds.sel(speed=speed)
    times = d.snapshot_time.values
    fig, axes = plt.subplots(len(times), 1, figsize=(8, 2.8 * len(times) + 0.4), sharex=True,
                             constrained_layout=True, squeeze=False)
    x = d.x.values
    for ax, ts in zip(axes[:, 0], times, strict=True):
        s = d.sel(snapshot_time=ts)
        for j, layer in enumerate(d.layer.values):
            dyn = 1e3 * s.snapshot.isel(layer=j).values
            tot = dyn + 1e3 * s.snapshot_dead_load.isel(layer=j).values
            line, = ax.plot(x, tot, label=f"{layer}, total")
            ax.plot(x, dyn, "--", color=line.get_color(), label=f"{layer}, dynamic")
        wheels = speed * ts - d.wheel_position.values
        on = (wheels >= x.min()) & (wheels <= x.max())
        ax.plot(wheels[on], np.zeros(on.sum()), "kv", label="wheels")
        ax.invert_yaxis()
        ax.set_ylabel(f"t = {ts:g} s\ndeflection (mm)\n(down positive)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    axes[-1, 0].set_xlabel("position x (m)")
    axes[0, 0].set_title(title or f"deflection along the track, v = {speed:g} m/s")
    return save(fig, path)


def pad_damping_figure(ds: xr.Dataset, path: Path) -> Path:
    """The paper's Fig. 5: |receptance| against frequency, one panel per pad-damping factor."""
    factors = ds.pad_damping_factor.values
    fig, axes = plt.subplots(1, len(factors), figsize=(4.3 * len(factors), 4), sharey=True,
                             constrained_layout=True)
    f = ds.frequency.values
    for ax, factor in zip(np.atleast_1d(axes), factors, strict=True):
        d = ds.sel(pad_damping_factor=factor)
        for v in d.speed.values:
            r = d.sel(speed=v)
            ax.semilogy(f, np.hypot(r.receptance_real, r.receptance_imag), label=f"v = {v:g} m/s")
        ax.set_title(f"pad damping x{factor:g}")
        ax.set_xlabel("frequency (Hz)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("|receptance| (m/N)")
    axes[0].legend(fontsize=8)
    return save(fig, path)


def stationary_figure(ds: xr.Dataset, path: Path) -> Path:
    """One-sided PSDs of contact force and rail displacement (wheel 1) for every speed, and
    the contact force's one-third-octave band levels."""
    fig, axes = plt.subplots(3, 1, figsize=(8, 9.5), constrained_layout=True)
    for v in ds.speed.values:
        d = ds.sel(speed=v).isel(wheel=0)
        label = f"v = {v:g} m/s (RMS {float(d.rms_contact_force) / 1e3:.3g} kN)"
        axes[0].loglog(d.psd_frequency, d.psd_contact_force, label=label)
        axes[1].loglog(d.psd_frequency, d.psd_rail_displacement, label=f"v = {v:g} m/s")
        axes[2].semilogx(d.band_frequency, d.band_level_contact_force, "o-", ms=3,
                         label=f"v = {v:g} m/s")
    axes[0].set_ylabel("contact force PSD,\nwheel 1 (N^2/Hz)")
    axes[1].set_ylabel("rail displacement PSD\nat wheel 1 (m^2/Hz)")
    axes[2].set_ylabel("contact force,\n1/3-octave bands\n(dB re 1 N)")
    for ax in axes:
        ax.set_xlabel("frequency (Hz)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_title(f"stationary response to the {ds.attrs.get('spectrum', '')} spectrum")
    return save(fig, path)


def sleeper_receptance_figure(f: np.ndarray, curves: dict[str, np.ndarray], path: Path,
                              track: str = "") -> Path:
    """Point receptances of a rail on sleepers at rest, one line per load position (over a
    sleeper, mid-span): magnitude (dB re 1 m/N) and phase against log frequency."""
    return _magnitude_phase(f, curves, path, (
        f"rail receptance at rest over a sleeper and at mid-span {track}").strip(),
        "point receptance")


def moving_load_figure(result: dict, path: Path) -> Path:
    """The deflection under a moving constant unit load across a bay (one line per speed),
    and its profile around the load over a sleeper and at mid-span; drawn downward."""
    fig, (ax_b, ax_p) = plt.subplots(2, 1, figsize=(7.5, 6.5), constrained_layout=True)
    x = np.asarray(result["position_in_bay_m"])
    xi = np.asarray(result["xi_m"])
    for v, row, prof in zip(result["speed_m_s"], result["deflection_m_per_n"],
                            result["profile_m_per_n"], strict=True):
        ax_b.plot(x, 1e9 * np.asarray(row), "o-", ms=3, label=f"v = {v:g} m/s")
        for label, p, style in zip(("load over a sleeper", "load at mid-span"), prof, ("-", "--"),
                                   strict=False):
            ax_p.plot(xi, 1e9 * np.asarray(p), style, label=f"{label}, v = {v:g} m/s")
    ax_b.set_xlabel("load position past a sleeper (m)")
    ax_b.set_ylabel("deflection under the load\n(mm per MN)")
    ax_p.set_xlabel("distance ahead of the load xi (m)")
    ax_p.set_ylabel("rail deflection\n(mm per MN)")
    for ax in (ax_b, ax_p):
        ax.invert_yaxis()
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    ax_b.set_title(f"moving constant load, {result.get('track_model', '')}")
    return save(fig, path)


def sleeper_passing_figure(result: dict, path: Path) -> Path:
    """The contact forces over one bay (first speed, every wheel) and the spectrum of the
    leading wheel's force at every speed, its sleeper-passing harmonics ``m v / d`` marked."""
    fig, (ax_t, ax_f) = plt.subplots(2, 1, figsize=(7.5, 6.5), constrained_layout=True)
    d = result["sleeper_spacing_m"]
    t = np.asarray(result["time_s"][0])
    rows = result["contact_force_n"][0]
    many = len(rows) > 8            # a whole train: the leading wheel named, the rest in grey
    for i, row in enumerate(rows):
        style = ({"color": "0.6", "lw": 0.6, "zorder": 1} if many and i else {})
        label = (f"wheel {i + 1}" if not many else "wheel 1 (leading)" if i == 0
                 else f"wheels 2 - {len(rows)}" if i == 1 else None)
        ax_t.plot(t * result["speed_m_s"][0] / d, 1e-3 * np.asarray(row), label=label, **style)
    ax_t.set_xlabel("leading wheel's position past a sleeper (bays)")
    ax_t.set_ylabel("contact force (kN)")
    ax_t.set_title(f"steady passage over sleepers, v = {result['speed_m_s'][0]:g} m/s, "
                   f"{result.get('track_model', '')}")
    amps = [np.abs(np.asarray(re[0]) + 1j * np.asarray(im[0]))
            for re, im in zip(result["force_harmonic_real_n"], result["force_harmonic_imag_n"],
                              strict=True)]
    floor = max(min(float(a.min()) for a in amps) / 3, 1e-9)
    for v, f, amp in zip(result["speed_m_s"], result["frequency_hz"], amps, strict=True):
        markers = ax_f.semilogy(f, amp, "o", ms=4, label=f"v = {v:g} m/s (harmonics m v/d)")
        ax_f.vlines(f, floor, amp, colors=markers[0].get_color(), lw=0.8)
    for s, v in enumerate(result["speed_m_s"] if "irregularity_frequency_hz" in result else ()):
        # the corrugation's forces at f_r + m v / d (two-sided orders, positive frequencies)
        f = result["irregularity_frequency_hz"][s] + np.asarray(
            result["irregularity_order"][s]) * v / d
        amp = np.abs(np.asarray(result["irregularity_force_real_n"][s][0])
                     + 1j * np.asarray(result["irregularity_force_imag_n"][s][0]))
        pos = (f > 0) & (amp > floor)
        ax_f.semilogy(f[pos], amp[pos], "x", ms=6,
                      label=f"v = {v:g} m/s: corrugation, f_r + m v/d")
    ax_f.set_ylim(bottom=floor)
    ax_f.set_xlabel("frequency (Hz)")
    ax_f.set_ylabel("leading wheel's force\namplitude (N)")
    for ax in (ax_t, ax_f):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    return save(fig, path)


def floquet_dispersion_figure(doc: dict, path: Path, title: str = "") -> Path:
    """The two Floquet waves of a rail on sleepers: wavenumber folded into the Brillouin zone
    and decay (dB/m) against frequency; undamped, the stop bands (decay > 0) shaded."""
    f = np.asarray(doc["frequency_hz"])
    k = np.asarray(doc["floquet_wavenumber_rad_per_m"])
    decay = np.asarray(doc["floquet_decay_db_per_m"])
    d = doc["sleeper_spacing_m"]
    fig, (ax_k, ax_d) = plt.subplots(2, 1, figsize=(7.5, 6.5), sharex=True,
                                     constrained_layout=True)
    for j, style in enumerate(("o", "s")):
        ax_k.plot(f, k[j], style, ms=2, label=f"Floquet wave {j + 1}")
        # a wave of a pass band does not decay (undamped): not drawn on the log axis
        ax_d.semilogy(f, np.where(decay[j] > 1e-3, decay[j], np.nan), style, ms=2,
                      label=f"Floquet wave {j + 1}")
    ax_k.axhline(np.pi / d, color="0.5", lw=0.8, ls="--", label="pi / d (pinned-pinned)")
    if doc.get("undamped"):
        stop = np.min(decay, axis=0) > 1e-3        # both waves decay: no wave propagates
        for a in (ax_k, ax_d):
            a.fill_between(f, 0, 1, where=stop, transform=a.get_xaxis_transform(),
                           color="0.85", label="stop band")
    ax_k.set_ylabel("wavenumber within the\nBrillouin zone (rad/m)")
    ax_d.set_ylabel("decay (dB/m)")
    ax_d.set_xlabel("frequency (Hz)")
    ax_k.set_title(title or f"Floquet waves, sleepers at {d:g} m"
                   + (" (undamped)" if doc.get("undamped") else ""))
    for a in (ax_k, ax_d):
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8)
    return save(fig, path)
