"""Figures of the mixing study (paper fig. 5 and its companions), Dataset in, Figure out.

Lengths are drawn in units of the filament's contour length ``L`` (the
datasets hold the project's length unit; ``filament.length`` converts), and
positions relative to the centre of the rings the tracers were seeded on.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

KIND_STYLE = {"power_law": ("-", "tab:red"), "exponential": ("--", "tab:green")}


def _length(ds: xr.Dataset) -> float:
    return float(ds.attrs["filament.length"])


def _label(ds: xr.Dataset) -> str:
    n_cycles = ds.sizes["strobe"] - 1
    return (
        rf"$\bar\mu$ = {float(ds.attrs['derived.mubar']):.3g}, "
        rf"$\sigma$ = {float(ds.attrs['flow.sigma']):g}, N = {int(ds.attrs['filament.n_beads'])}, "
        f"{ds.sizes['tracer']} tracers, {n_cycles} periods"
    )


def _ring_centre(ds: xr.Dataset) -> np.ndarray:
    """Centre of the seeding rings (the mean of the seeded positions, z at the filament's plane)."""
    centre = ds["tracer_position"].isel(strobe=0).values.mean(axis=0)
    centre[2] -= float(ds.attrs.get("tracers.offset", 0.0))
    return centre


def _limits(values: np.ndarray, floor: float) -> tuple[float, float]:
    """The data's range with a 5 % margin, at least ``floor`` wide; the 0.5 to 99.5
    percentile range instead when a few outliers would more than double it."""
    lo, hi = np.percentile(values, [0.5, 99.5])
    if values.max() - values.min() < 2.0 * (hi - lo):
        lo, hi = values.min(), values.max()
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo) * 1.05
    half = max(half, 0.5 * floor)
    return mid - half, mid + half


def tracer_snapshot_figure(ds: xr.Dataset, snapshots=None):
    """Fig. 5A,B: tracers at t = 0 and at ``snapshots`` (multiples of T), by initial radius.

    One row per time (those beyond the run are left out), columns x-y (the
    filament's plane, with the filament) and x-z; coordinates relative to the
    rings' centre in units of L. Each panel's range holds 99 % of the tracers
    (the count outside is written in the panel); the x-y panels are square
    with equal scales, the x-z panels have a z range fitted to the data. ``snapshots``
    defaults to the run's ``tracers.snapshot_periods``.
    """
    if snapshots is None:
        raw = str(ds.attrs.get("tracers.snapshot_periods", "8,128"))
        snapshots = [int(v) for v in raw.split(",") if v.strip()]
    last = ds.sizes["strobe"] - 1
    picks = [0] + [int(s) for s in np.atleast_1d(snapshots) if 0 < int(s) <= last]
    picks = sorted(set(picks))
    length = _length(ds)
    centre = _ring_centre(ds)
    radius = ds["initial_radius"].values / length
    size = float(np.clip(3000.0 / max(radius.size, 1), 2.0, 25.0))
    fig, axes = plt.subplots(
        len(picks),
        2,
        figsize=(10, 3.6 * len(picks)),
        squeeze=False,
        layout="constrained",
        gridspec_kw={"width_ratios": [1, 1.6]},
    )
    scatter = None
    for row, k in enumerate(picks):
        pos = (ds["tracer_position"].isel(strobe=k).values - centre) / length
        fil = ds["filament_position"].isel(strobe=k).values
        fil3 = np.zeros((fil.shape[0], 3))
        fil3[:, : fil.shape[1]] = fil
        fil3 = (fil3 - centre) / length
        for col, (c, name) in enumerate(((1, "y"), (2, "z"))):
            ax = axes[row][col]
            scatter = ax.scatter(
                pos[:, 0], pos[:, c], c=radius, s=size, cmap="viridis", lw=0, rasterized=True
            )
            ax.plot(fil3[:, 0], fil3[:, c], "k-", lw=1.0, label="filament")
            xlim = _limits(np.concatenate([pos[:, 0], fil3[:, 0]]), 0.2)
            ylim = _limits(np.concatenate([pos[:, c], fil3[:, c]]), 0.2 if c == 1 else 0.05)
            if c == 1:  # a square panel with equal spans: equal scales in the filament's plane
                half = 0.5 * max(xlim[1] - xlim[0], ylim[1] - ylim[0])
                xlim = (0.5 * sum(xlim) - half, 0.5 * sum(xlim) + half)
                ylim = (0.5 * sum(ylim) - half, 0.5 * sum(ylim) + half)
                ax.set_box_aspect(1.0)
            outside = np.sum(
                (pos[:, 0] < xlim[0])
                | (pos[:, 0] > xlim[1])
                | (pos[:, c] < ylim[0])
                | (pos[:, c] > ylim[1])
            )
            ax.set_xlim(*xlim)
            ax.set_ylim(*ylim)
            ax.set_xlabel(r"$x / L$")
            ax.set_ylabel(rf"${name} / L$")
            ax.set_title(f"t = {int(ds['strobe'][k])} T, x-{name}", fontsize=9, loc="left")
            if outside:
                ax.text(
                    0.99,
                    0.02,
                    f"{outside} outside",
                    transform=ax.transAxes,
                    ha="right",
                    va="bottom",
                    fontsize=7,
                    color="0.3",
                )
            ax.tick_params(labelsize=8)
    axes[0][0].legend(fontsize=7, loc="upper left")
    fig.colorbar(scatter, ax=axes, shrink=0.6, label="initial ring radius / L")
    fig.suptitle(f"tracers (fig. 5A,B), L = {length:g}: {_label(ds)}", fontsize=9)
    return fig


def _slope_label(ds, prefix, name):
    value = float(ds.attrs.get(prefix, np.nan))
    if not np.isfinite(value):
        return f"{name}: no fit"
    lo = float(ds.attrs.get(f"{prefix}_ci_low", np.nan))
    hi = float(ds.attrs.get(f"{prefix}_ci_high", np.nan))
    conf = float(ds.attrs.get(f"{prefix}_confidence", 0.95))
    return f"{name} {value:.3f} [{lo:.3f}, {hi:.3f}] ({conf:.0%})"


def msd_figure(ds: xr.Dataset):
    """Fig. 5C: the MSD (raw and about the mean drift) and its local slope against q.

    Top: ``<rho^2>/L^2`` on log-log axes with guides of slope 1 and 2 and the
    fitted slopes over the last decade of the whole window (intervals from
    the tracer groups). Bottom: the local slope ``d log MSD / d log q`` with
    the cells' last-decade slopes (time blocks x tracer groups) as shaded
    intervals, against 1 (diffusion) and 2 (ballistic).
    """
    length = _length(ds)
    q = ds["q"].values[1:]
    msd = ds["msd"].values[1:] / length**2
    centred = ds["msd_centred"].values[1:] / length**2
    fig, (ax, ax_s) = plt.subplots(
        2,
        1,
        figsize=(6.4, 7.4),
        sharex=True,
        layout="constrained",
        gridspec_kw={"height_ratios": [1.5, 1]},
    )
    ax.loglog(q, msd, "-", color="tab:blue", lw=1.6, label=r"$\langle\rho^2\rangle$ (raw)")
    ax.loglog(
        q,
        centred,
        "--",
        color="tab:orange",
        lw=1.6,
        label=r"$\langle|\rho - \langle\rho\rangle|^2\rangle$ (about the mean drift)",
    )
    if q.size:
        anchor = np.sqrt(msd[0] * msd[-1]) if msd[-1] > 0 else msd[0]
        q_anchor = np.sqrt(q[0] * q[-1])
        for power, style in ((1, "k:"), (2, "k-.")):
            ax.loglog(q, anchor * (q / q_anchor) ** power, style, lw=0.8, label=f"slope {power}")
    for prefix, colour, name in (
        ("msd.window_slope", "tab:blue", "raw"),
        ("msd_centred.window_slope", "tab:orange", "drift removed"),
    ):
        slope = float(ds.attrs.get(prefix, np.nan))
        if np.isfinite(slope):
            lo, hi = int(ds.attrs[f"{prefix}_q_min"]), int(ds.attrs[f"{prefix}_q_max"])
            qf = np.geomspace(lo, hi, 20)
            data = msd if "centred" not in prefix else centred
            ref = np.interp(np.log(np.sqrt(lo * hi)), np.log(q), np.log(data))
            ax.loglog(
                qf,
                np.exp(ref) * (qf / np.sqrt(lo * hi)) ** slope,
                color=colour,
                lw=4,
                alpha=0.35,
                label=_slope_label(ds, prefix, f"fit q = {lo}-{hi}, {name}"),
            )
    ax.set_ylabel(r"MSD / $L^2$")
    ax.set_title(f"MSD (fig. 5C): {_label(ds)}", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")

    lag = ds["lag_q"].values
    ax_s.semilogx(lag, ds["msd_local_slope"].values, "o-", ms=3, color="tab:blue", label="raw")
    ax_s.semilogx(
        lag,
        ds["msd_centred_local_slope"].values,
        "s--",
        ms=3,
        mfc="none",
        color="tab:orange",
        label="about the mean drift",
    )
    for prefix, colour in (("msd.slope", "tab:blue"), ("msd_centred.slope", "tab:orange")):
        lo_ci = float(ds.attrs.get(f"{prefix}_ci_low", np.nan))
        hi_ci = float(ds.attrs.get(f"{prefix}_ci_high", np.nan))
        if np.isfinite(lo_ci) and np.isfinite(hi_ci):
            q_lo, q_hi = int(ds.attrs[f"{prefix}_q_min"]), int(ds.attrs[f"{prefix}_q_max"])
            cells = ds.attrs.get(f"{prefix}_cells", "")
            ax_s.fill_between(
                [q_lo, q_hi],
                lo_ci,
                hi_ci,
                color=colour,
                alpha=0.2,
                lw=0,
                label=_slope_label(ds, prefix, f"cells {cells}, q = {q_lo}-{q_hi}:"),
            )
    ax_s.axhline(1.0, color="k", lw=0.8, ls=":")
    ax_s.axhline(2.0, color="k", lw=0.8, ls="-.")
    top = np.nanmax(np.concatenate([ds["msd_local_slope"].values, [2.0]]))
    ax_s.set_ylim(0.0, min(max(2.5, top + 0.2), 4.0))
    ax_s.set_xlabel("q (periods)")
    ax_s.set_ylabel(r"$d \log \langle\rho^2\rangle / d \log q$")
    ax_s.grid(True, which="both", alpha=0.3)
    ax_s.legend(fontsize=7, loc="lower left")
    return fig


def _tail_text(sel, kind):
    par = float(sel["tail_parameter"].sel(kind=kind))
    lo = float(sel["tail_ci_low"].sel(kind=kind))
    hi = float(sel["tail_ci_high"].sel(kind=kind))
    symbol = r"\alpha" if kind == "power_law" else r"\lambda L"
    scale = 1.0 if kind == "power_law" else float(sel.attrs["filament.length"])
    text = rf"${symbol}$ = {par * scale:.3g} [{lo * scale:.3g}, {hi * scale:.3g}]"
    p = float(sel["tail_gof_p"].sel(kind=kind))
    if np.isfinite(p):
        text += f", GoF p = {p:.2g}"
    return text


def cpdf_figure(ds: xr.Dataset):
    """CCDF P(|dX_c| >= x) of each per-cycle displacement component with the fitted tails.

    In plane (x, y): log-log axes; out of plane (z): semi-log axes. Both
    maximum-likelihood tails are drawn above their ``x_min`` (the KS choice),
    scaled to the tail's share of the samples, with their intervals; a guide
    of slope -3 (the paper's in-plane claim) starts at the power law's x_min.
    The title of each panel gives Vuong's z (power law against exponential).
    """
    length = _length(ds)
    prob = ds["ccdf_probability"].values
    n_total = float(ds.sizes["cycle"] * ds.sizes["tracer"])
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6), squeeze=False, layout="constrained")
    for ax, comp in zip(axes[0], ds["xyz"].values, strict=True):
        sel = ds.sel(xyz=comp)
        sel.attrs = ds.attrs
        x = sel["ccdf_abs_displacement"].values / length
        ok = x > 0
        ax.plot(x[ok], prob[ok], ".", ms=2.5, color="tab:blue", label="data")
        for kind in ("power_law", "exponential"):
            par = float(sel["tail_parameter"].sel(kind=kind))
            if not np.isfinite(par):
                continue
            u = float(sel["tail_x_min"].sel(kind=kind)) / length
            share = float(sel["tail_n"].sel(kind=kind)) / n_total
            xs = np.geomspace(u, max(x.max(), u * 1.01), 60)
            if kind == "power_law":
                ys = share * (xs / u) ** -par
            else:
                ys = share * np.exp(-par * length * (xs - u))
            style, colour = KIND_STYLE[kind]
            name = "power law" if kind == "power_law" else "exponential"
            ax.plot(xs, ys, style, color=colour, lw=1.5, label=f"{name}: {_tail_text(sel, kind)}")
        u_pl = float(sel["tail_x_min"].sel(kind="power_law")) / length
        if str(comp) != "z" and np.isfinite(u_pl):
            share = float(sel["tail_n"].sel(kind="power_law")) / n_total
            xs = np.geomspace(u_pl, max(x.max(), u_pl * 1.01), 20)
            ax.plot(xs, 0.5 * share * (xs / u_pl) ** -3.0, "k:", lw=1.0, label="slope -3 (paper)")
        z = float(sel["tail_lr_z"].sel(kind=KIND_FOR[str(comp)]))
        where = "out of plane" if str(comp) == "z" else "in plane"
        ax.set_title(f"{where}: |d{comp}|; Vuong z = {z:.3g} (> 0: power law)", fontsize=9)
        if str(comp) != "z":
            ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(rf"$|\Delta {comp}| / L$ per period")
        ax.set_ylabel(r"$P(|\Delta X| \geq x)$")
        ax.set_ylim(max(prob.min() * 0.5, 1e-8), 1.5)
        if str(comp) != "z" and np.any(prob <= 0.99):
            ax.set_xlim(left=0.5 * x[np.argmax(prob <= 0.99)])  # the flat top says nothing
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="lower left")
    fig.suptitle(f"CCDF of per-period displacements: {_label(ds)}", fontsize=9)
    return fig


# the tail fit whose threshold a panel's Vuong z is quoted at: the paper's claimed law
KIND_FOR = {"x": "power_law", "y": "power_law", "z": "exponential"}


def window_state_figure(ds: xr.Dataset):
    """The filament's state over the spin-up and the tracer window, and sub-window statistics.

    Panels against the period index (the spin-up at negative indices, shaded):
    max |kappa| L and end-to-end / L; Theta; the tangent's log growth per
    period with each block's Lyapunov exponent (two standard errors) and
    label; then per time block the MSD slope and the tail parameters, with
    intervals from the tracer groups.
    """
    n_spin = ds.sizes["spin_up_strobe"] - 1
    j = ds["strobe"].values
    js = ds["spin_up_strobe"].values - n_spin
    fig, axes = plt.subplots(5, 1, figsize=(9, 13), sharex=True, layout="constrained")
    ax_k, ax_t, ax_l, ax_m, ax_p = axes
    ax_k.plot(js, ds["spin_up_max_curvature"].values, "-", color="0.5", lw=0.8)
    ax_k.plot(
        j,
        ds["filament_max_curvature"].values,
        "-",
        color="tab:blue",
        lw=0.8,
        label=r"max $|\kappa| L$",
    )
    ax_e = ax_k.twinx()
    ax_e.plot(j, ds["filament_end_to_end"].values, "-", color="tab:orange", lw=0.8)
    ax_e.set_ylabel("end-to-end / L", color="tab:orange")
    ax_k.set_ylabel(r"max $|\kappa| L$", color="tab:blue")
    ax_t.plot(js, ds["spin_up_theta"].values, ".", ms=2, color="0.5")
    ax_t.plot(j, ds["filament_theta"].values, ".", ms=2, color="tab:blue")
    ax_t.set_ylabel(r"$\Theta$ (rad)")
    growth = ds["filament_log_growth"].values
    ax_l.plot(ds["cycle"].values + 0.5, growth, ".", ms=2, color="0.6", label="per period")
    if ds.sizes.get("state_block", 0):
        mid = 0.5 * (ds["state_block_start"].values + ds["state_block_stop"].values)
        lam = ds["state_block_lyapunov"].values
        err = 2 * ds["state_block_lyapunov_stderr"].values
        ax_l.errorbar(
            mid,
            lam,
            yerr=err,
            fmt="o",
            ms=4,
            color="tab:red",
            capsize=2,
            label=f"per {int(ds.attrs['window.block_periods'])}-period block",
        )
    ax_l.axhline(0.0, color="k", lw=0.8)
    ax_l.set_ylabel("log growth / period")
    verdict = ds.attrs.get("window.verdict", "")
    ax_l.set_title(
        f"Lyapunov exponent of the period map; window: {verdict or 'not judged'}",
        fontsize=9,
        loc="left",
    )
    ax_l.legend(fontsize=7, loc="upper right")
    if ds.sizes.get("time_block", 0):
        mid = 0.5 * (ds["time_block_start"].values + ds["time_block_stop"].values)
        for name, colour, label in (
            ("block_msd_slope", "tab:blue", "raw"),
            ("block_msd_centred_slope", "tab:orange", "drift removed"),
        ):
            val = ds[name].values
            lo, hi = ds[f"{name}_ci_low"].values, ds[f"{name}_ci_high"].values
            ax_m.errorbar(
                mid, val, yerr=[val - lo, hi - val], fmt="o", capsize=3, color=colour, label=label
            )
        ax_m.axhline(1.0, color="k", ls=":", lw=0.8)
        p = float(ds.attrs.get("msd.subwindow_p", np.nan))
        ax_m.set_title(
            f"MSD slope per time block (last decade of the block); agreement p = {p:.2g}",
            fontsize=9,
            loc="left",
        )
        ax_m.legend(fontsize=7)
        for k, (comp, kind, marker) in enumerate(
            (("x", "power_law", "o"), ("y", "power_law", "s"), ("z", "exponential", "^"))
        ):
            sel = ds.sel(xyz=comp, kind=kind)
            whole = float(sel["tail_parameter"])
            val = sel["tail_block_parameter"].values / whole
            lo = sel["tail_block_ci_low"].values / whole
            hi = sel["tail_block_ci_high"].values / whole
            p = float(ds.attrs.get(f"tail.{comp}.{kind}.subwindow_p", np.nan))
            name = r"$\alpha$" if kind == "power_law" else r"$\lambda$"
            shift = (k - 1) * 0.01 * (ds.sizes["strobe"] - 1)
            ax_p.errorbar(
                mid + shift,
                val,
                yerr=[val - lo, hi - val],
                fmt=marker,
                capsize=3,
                label=f"{name} of |d{comp}| (agreement p = {p:.2g})",
            )
        ax_p.axhline(1.0, color="k", lw=0.8)
        ax_p.set_title(
            "tail parameters per time block / the whole window's (at its x_min)",
            fontsize=9,
            loc="left",
        )
        ax_p.legend(fontsize=7)
    for ax in axes:
        ax.axvspan(js.min() if js.size else 0, 0, color="0.9", lw=0)
        ax.grid(True, alpha=0.3)
    ax_m.set_ylabel("MSD slope")
    ax_p.set_ylabel("block / window")
    ax_p.set_xlabel("period index j (t = jT; spin-up shaded)")
    fig.suptitle(f"the filament's state over the tracer window: {_label(ds)}", fontsize=9)
    return fig


def tracer_bench_figure(ds: xr.Dataset):
    """Cost of the tracer advection per case: steps, work and time per period, throughput."""
    labels = [
        f"{c}\nf = {f:g}\n{int(t)} thread{'s' if int(t) > 1 else ''}"
        for c, f, t in zip(
            ds["controller"].values,
            ds["substep_fraction"].values,
            ds["threads"].values,
            strict=True,
        )
    ]
    x = np.arange(ds.sizes["case"])
    fig, axes = plt.subplots(1, 4, figsize=(17, 4.4), layout="constrained")
    ax = axes[0]
    ax.bar(x - 0.3, ds["steps_per_period"], 0.2, label="accepted")
    ax.bar(x - 0.1, ds["rejected_per_period"], 0.2, label="rejected")
    ax.bar(x + 0.1, ds["substeps_per_period"], 0.2, label="sub-steps")
    if "subrejected_per_period" in ds:
        ax.bar(x + 0.3, ds["subrejected_per_period"], 0.2, label="sub-steps rejected")
    ax.set_ylabel("tracer steps per period")
    ax.legend(fontsize=8)
    axes[1].bar(x, ds["pairs_per_period"], color="tab:purple")
    axes[1].set_ylabel("tracer-bead pairs per period")
    axes[2].bar(x, ds["wall_time_per_period_s"], color="tab:gray", label="all")
    axes[2].bar(
        x,
        ds["wall_time_per_period_s"] * ds["velocity_time_share"],
        0.5,
        color="tab:blue",
        label="in the velocity",
    )
    axes[2].set_ylabel("wall time per period (s)")
    axes[2].legend(fontsize=8)
    axes[3].bar(x, ds["pairs_per_s"], color="tab:green", label="advection")
    axes[3].bar(x, ds["velocity_pairs_per_s"], 0.5, color="tab:olive", label="velocity alone")
    for name, style in (("serial", "--"), ("threaded", ":")):
        rate = float(ds.attrs.get(f"velocity_{name}_pairs_per_s", np.nan))
        axes[3].axhline(
            rate, color="k", ls=style, lw=1, label=f"repeated calls, {name}: {rate:.3g}"
        )
    axes[3].set_ylabel("tracer-bead pairs per second")
    axes[3].legend(fontsize=7)
    for ax in axes:
        ax.set_xticks(x, labels, fontsize=7)
        ax.grid(True, axis="y", alpha=0.3)
    fig.suptitle(
        f"tracer advection cost: {int(ds.attrs['n_tracers'])} tracers x "
        f"{int(ds.attrs['filament.n_beads'])} beads, {ds.attrs['bench.periods']} period(s) per "
        f"case from one state; load average {float(ds.attrs['load_average_1min']):.1f} "
        "(shared 2-core machine)",
        fontsize=9,
    )
    return fig
