"""Figures: one function per figure, Dataset(s) in, matplotlib Figure out.

Nothing is computed here beyond selecting and arranging what the datasets
hold; :func:`save_figure` writes atomically.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402
from matplotlib.ticker import NullFormatter  # noqa: E402


def save_figure(fig, *paths) -> None:
    """Save ``fig`` to each path (format from the suffix), atomically, and close it."""
    from ..io import publish_file

    for path in paths:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
        os.close(fd)
        try:
            fig.savefig(tmp, dpi=150, bbox_inches="tight")
            publish_file(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
    plt.close(fig)


def _param_label(ds: xr.Dataset) -> str:
    return (
        rf"$\bar\mu$ = {float(ds.attrs['derived.mubar']):.3g}, "
        rf"$\sigma$ = {float(ds.attrs['flow.sigma']):g}, N = {int(ds.attrs['filament.n_beads'])}, "
        f"{ds.attrs['integrator']} rtol={float(ds.attrs['integrator.rtol']):g}"
    )


def run_shapes_figure(ds: xr.Dataset, max_shapes: int = 6):
    """Filament shapes at up to ``max_shapes`` period ends (left) and kappa(s) (right)."""
    n_strobe = ds.sizes["strobe"]
    picks = np.unique(np.linspace(0, n_strobe - 1, min(max_shapes, n_strobe)).round().astype(int))
    fig, (ax_shape, ax_kappa) = plt.subplots(1, 2, figsize=(10, 4.5))
    cmap = plt.get_cmap("viridis")
    rest = float(ds.attrs["derived.rest_length"])
    arc = ds["joint"].values * rest
    for rank, k in enumerate(picks):
        colour = cmap(rank / max(len(picks) - 1, 1))
        pos = ds["position"].isel(strobe=k).values
        label = f"t = {int(ds['strobe'][k])} T"
        # shapes are drawn relative to their midpoint so that drift does not hide them
        mid = pos[pos.shape[0] // 2]
        ax_shape.plot(pos[:, 0] - mid[0], pos[:, 1] - mid[1], color=colour, label=label)
        if "curvature" in ds:
            ax_kappa.plot(arc, ds["curvature"].isel(strobe=k).values, color=colour, label=label)
    ax_shape.set_aspect("equal", adjustable="datalim")
    ax_shape.set_xlabel("x - x_mid")
    ax_shape.set_ylabel("y - y_mid")
    ax_shape.set_title("shape at period ends")
    ax_kappa.set_xlabel("arc length s")
    ax_kappa.set_ylabel(r"curvature $\kappa(s)$")
    ax_kappa.set_title(r"$\kappa(s)$ at period ends")
    ax_kappa.legend(fontsize=8)
    fig.suptitle(_param_label(ds), fontsize=10)
    fig.tight_layout()
    return fig


def work_precision_figure(ds: xr.Dataset):
    """Error at T/2 against wall time per period, one panel per case, one line per method."""
    cases = list(ds["case"].values)
    ncols = min(4, len(cases))
    nrows = -(-len(cases) // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.6 * ncols, 4.2 * nrows), squeeze=False)
    for ax in axes.ravel()[len(cases) :]:
        ax.set_visible(False)
    markers = "os^vD<>p*h"
    for ci, ax in enumerate(axes.ravel()[: len(cases)]):
        sub = ds.isel(case=ci)
        for k, method in enumerate(ds["method"].values):
            # positional: string coordinates read back from NetCDF need not be indexes
            row = sub.isel(method=k)
            ok = np.isfinite(row["error_half"].values) & np.isfinite(row["wall_time"].values)
            probed = float(row["probed_wall_time"]) if "probed_wall_time" in row else np.nan
            if not ok.any() and np.isfinite(probed):
                # skipped by the time budget: its probed cost, as a line
                ax.axvline(probed, color=f"C{k % 10}", ls="--", lw=1.0)
                ax.text(
                    probed, 0.97, f" {method}\n (probed)", transform=ax.get_xaxis_transform(),
                    va="top", ha="right", fontsize=7, color=f"C{k % 10}",
                )  # fmt: skip
                continue
            if not ok.any():
                continue
            ax.loglog(
                row["wall_time"].values[ok],
                row["error_half"].values[ok],
                marker=markers[k % len(markers)],
                color=f"C{k % 10}",  # one colour per method across panels
                label=str(method),
            )
        # the targets: error 1e-6 at T/2 for at most 20 ms per period
        ax.axhline(1e-6, color="grey", lw=0.8, ls=":")
        ax.axvline(0.02, color="grey", lw=0.8, ls=":")
        amp = float(sub["amplification_period"])
        extra = ""
        if "drag" in sub.coords and str(sub["drag"].values) != "local":
            extra = f", {sub['drag'].values} drag, N = {int(sub['n_beads'])}"
            extra += f"\nreference {sub['reference_method'].values}"
        elif "n_beads" in sub.coords:
            extra = f", N = {int(sub['n_beads'])}"
        ax.set_title(
            rf"$\bar\mu$ = {float(sub['mubar']):.3g}, warm {int(sub['warm_periods'])} T{extra}"
            f"\namplification over T: {amp:.2g}",
            fontsize=9,
        )
        ax.set_xlabel("wall time per period [s]")
        ax.set_ylabel("max bead error at T/2")
        # a panel spanning less than a decade labels its minor ticks, which overlap
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.grid(True, which="both", alpha=0.3)
    # one legend for all panels: a method skipped in one case still appears
    handles, labels = {}, []
    for ax in axes.ravel():
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            if label not in handles:
                handles[label] = handle
                labels.append(label)
    axes[0][0].legend([handles[k] for k in labels], labels, fontsize=8)
    fig.suptitle(
        "work-precision (tolerance ladder rtol = atol; reference rodas4 at 1e-11, "
        "ros34pw2 for non-local drag)"
    )
    fig.tight_layout()
    return fig


def spatial_figure(ds: xr.Dataset):
    """Theta after one period, cost, steps and error per period against the number of beads."""
    n = ds["n_beads"].values
    fig, axes = plt.subplots(2, 2, figsize=(10, 7.5))
    (ax_t, ax_c), (ax_s, ax_e) = axes
    if "theta_reference" in ds:
        ax_t.semilogx(n, ds["theta_reference"].values, "ko-", base=2, label="reference")
    methods = [str(m) for m in ds["method"].values] if "method" in ds.dims else [None]
    for k, method in enumerate(methods):
        sel = ds.isel(method=k) if method is not None else ds
        label = method or "measured"
        ax_t.semilogx(n, sel["theta"].values, ".:", base=2, label=f"{label} at tol")
        wall = sel["wall_time"].values
        (line,) = ax_c.plot(n, wall, "o-", label=label)
        ok = np.isfinite(wall)
        if ok.any():
            first = np.argmax(ok)
            guide = wall[first] * n / n[first]
            ax_c.plot(n, guide, "--", color=line.get_color(), lw=0.7)
        steps = sel["n_steps"].values.astype(float)
        steps[steps < 0] = np.nan
        ax_s.semilogx(n, steps, "o-", base=2, label=label)
        if "error_half" in sel:
            ax_e.plot(n, sel["error_half"].values, "o-", label=label)
    tol = float(ds.attrs["tol"])
    for ax in (ax_c, ax_e):
        ax.set_xscale("log", base=2)
        ax.set_yscale("log")
    ax_t.set_xlabel("N (beads)")
    ax_t.set_ylabel(r"$\Theta$ at t = T [rad]")
    ax_t.set_title("spatial convergence of Theta")
    ax_c.set_xlabel("N (beads)")
    ax_c.set_ylabel("wall time per period [s]")
    ax_c.set_title(f"cost per period, tol {tol:g} (dashed: linear in N)")
    ax_s.set_xlabel("N (beads)")
    ax_s.set_ylabel("steps per period")
    ax_s.set_ylim(bottom=0)
    ax_s.set_title("steps per period")
    ax_e.axhline(tol, color="k", lw=0.8, ls="--", label="tolerance")
    ax_e.set_xlabel("N (beads)")
    ax_e.set_ylabel("max bead error at T/2 [length]")
    ax_e.set_title("error against the reference")
    for ax in axes.ravel():
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def stiffness_figure(ds: xr.Dataset):
    """Steps per period against mubar for each method at one tolerance."""
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    mubar = ds["mubar"].values
    for k, method in enumerate(ds["method"].values):
        steps = ds["n_steps"].isel(method=k).values.astype(float)
        steps[steps < 0] = np.nan
        if np.isfinite(steps).any():
            ax.loglog(mubar, steps, "o-", label=str(method))
    ax.set_xlabel(r"$\bar\mu$")
    ax.set_ylabel("steps per period")
    ax.set_title(f"steps per period, tol {float(ds.attrs['tol']):g}")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


PHASE_STYLE = {
    # phase: (marker, colour, label)
    "straight": ("o", "0.6", "straight"),
    "buckled": ("s", "tab:blue", "buckled (period 1)"),
    "periodic": ("^", "tab:green", "periodic (n > 1)"),
    "complex": ("*", "tab:red", "complex"),
    "complex_transient": ("D", "tab:orange", "complex transient"),
}


def phase_diagram_figure(ds: xr.Dataset):
    """Fig. 2A: phase of each (mubar, sigma) point, periods written next to periodic ones."""
    from ..dynamics.phases import PHASES

    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    sig, mub = np.meshgrid(ds["sigma"].values, ds["mubar"].values, indexing="ij")
    codes = ds["phase_code"].values
    for code, phase in enumerate(PHASES):
        mask = codes == code
        if not mask.any():
            continue
        marker, colour, label = PHASE_STYLE[phase]
        ax.scatter(mub[mask], sig[mask], marker=marker, c=colour, s=60, label=label, zorder=3)
    periods = ds["period"].values
    for (i, j), period in np.ndenumerate(periods):
        if codes[i, j] == PHASES.index("periodic") and period > 1:
            ax.annotate(f"{int(period)}", (mub[i, j], sig[i, j]), xytext=(4, 4),
                        textcoords="offset points", fontsize=7)  # fmt: skip
    invalid = ds["valid"].values == 0
    if invalid.any():
        ax.scatter(mub[invalid], sig[invalid], marker="x", c="k", s=80, label="self-crossing")
    ax.set_xscale("log")
    ax.set_xlabel(r"$\bar\mu$")
    ax.set_ylabel(r"$\sigma$")
    ax.set_title("phase diagram (fig. 2A)")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return fig


def theta_map_figure(run: xr.Dataset, transient: int, show: int = 60):
    """Fig. 3C: Theta_n against n, and the return map Theta_{n+1}(Theta_n) with a cobweb."""
    theta = np.asarray(run["theta"].values)[transient + 1 :]
    fig, (ax_n, ax_map) = plt.subplots(1, 2, figsize=(10, 4.2))
    n = np.arange(theta.size) + transient + 1
    ax_n.plot(n[-show:], theta[-show:], "o-", ms=3)
    ax_n.set_xlabel("n (period ends)")
    ax_n.set_ylabel(r"$\Theta_n$ [rad]")
    ax_n.set_title(r"$\Theta$ at period ends")
    ax_map.plot(theta[:-1], theta[1:], ".", ms=4, label=r"$(\Theta_n, \Theta_{n+1})$")
    web_x, web_y = [], []
    for a, b in zip(theta[-show:-1], theta[-show + 1 :], strict=False):
        web_x += [a, a, b]
        web_y += [a, b, b]
    ax_map.plot(web_x, web_y, "-", lw=0.6, color="tab:red", alpha=0.7, label="cobweb")
    lo, hi = float(theta.min()), float(theta.max())
    pad = 0.05 * (hi - lo + 1e-12)
    ax_map.plot([lo - pad, hi + pad], [lo - pad, hi + pad], "k--", lw=0.8)
    ax_map.set_xlabel(r"$\Theta_n$")
    ax_map.set_ylabel(r"$\Theta_{n+1}$")
    ax_map.set_title("return map")
    ax_map.legend(fontsize=8)
    fig.suptitle(_param_label(run), fontsize=10)
    fig.tight_layout()
    return fig


def bifurcation_figure(ds: xr.Dataset):
    """Fig. 4: Theta at period ends after the transient, against mubar."""
    fig, ax = plt.subplots(figsize=(8, 4.2))
    mub = np.repeat(ds["mubar"].values[:, None], ds.sizes["sample"], axis=1)
    ax.scatter(mub.ravel(), ds["theta"].values.ravel(), s=2, c="k")
    ax.set_xscale("log")
    ax.set_xlabel(r"$\bar\mu$")
    ax.set_ylabel(r"$\Theta$ [rad]")
    ax.set_title(rf"bifurcation diagram, $\sigma$ = {float(ds.attrs['flow.sigma']):g} (fig. 4)")
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return fig


def setup_sketch_figure(run: xr.Dataset):
    """Fig. 1: the filament at t = 0 (a simulated state) and the shear at T/4 and 3T/4."""
    pos = run["position"].isel(strobe=0).values
    shear = float(run.attrs["flow.shear_rate"])
    length = float(run.attrs["filament.length"])
    fig, axes = plt.subplots(1, 2, figsize=(8, 4.5), sharey=True)
    for ax, phase, title in zip(axes, (0.25, 0.75), ("t = T/4", "t = 3T/4"), strict=True):
        gdot = shear * np.sin(2 * np.pi * phase)
        ys = np.linspace(-0.5 * length, 0.5 * length, 9)
        scale = 0.25 / max(abs(gdot) * 0.5 * length, 1e-12)
        for y in ys:
            u = gdot * y * scale
            if abs(u) > 1e-9:
                ax.annotate(
                    "",
                    xy=(u, y),
                    xytext=(0.0, y),
                    arrowprops={"arrowstyle": "->", "color": "tab:blue", "lw": 1.2},
                )
        ax.plot(pos[:, 0] - pos[:, 0].mean(), pos[:, 1], "k-", lw=2.5, label="filament")
        ax.plot(pos[[0, -1], 0] - pos[:, 0].mean(), pos[[0, -1], 1], "ko", ms=4)
        ax.set_title(rf"{title}: $\dot\gamma$ = {gdot:+.2g}")
        ax.set_xlim(-0.4 * length, 0.4 * length)
        ax.set_aspect("equal")
        ax.set_xlabel("x")
    axes[0].set_ylabel("y")
    fig.suptitle(r"set-up: $U_0 = S \sin(\omega t)\, y\, \hat{x}$, filament at t = 0", fontsize=10)
    fig.tight_layout()
    return fig


def _mixing_label(ds: xr.Dataset) -> str:
    return (
        rf"$\bar\mu$ = {float(ds.attrs['derived.mubar']):.3g}, "
        rf"$\sigma$ = {float(ds.attrs['flow.sigma']):g}, N = {int(ds.attrs['filament.n_beads'])}, "
        f"{ds.sizes['tracer']} tracers"
    )


def tracer_snapshot_figure(ds: xr.Dataset, snapshot: int = 8):
    """Fig. 5A,B: tracers at t = 0 and t = snapshot T (or the last period end), by initial radius.

    Rows: the two times; columns: x-y (the filament's plane, filament drawn)
    and x-z projections. Colour: radius of the ring each tracer started on.
    """
    last = ds.sizes["strobe"] - 1
    picks = [0, min(int(snapshot), last)]
    radius = ds["initial_radius"].values
    size = float(np.clip(4000.0 / max(radius.size, 1), 3.0, 30.0))
    fig, axes = plt.subplots(2, 2, figsize=(10, 8.5), squeeze=False)
    scatter = None
    for row, k in enumerate(picks):
        pos = ds["tracer_position"].isel(strobe=k).values
        fil = ds["filament_position"].isel(strobe=k).values
        t_label = f"t = {int(ds['strobe'][k])} T"
        for col, (c, name) in enumerate(((1, "y"), (2, "z"))):
            ax = axes[row][col]
            scatter = ax.scatter(pos[:, 0], pos[:, c], c=radius, s=size, cmap="viridis", lw=0)
            if c == 1:
                ax.plot(fil[:, 0], fil[:, 1], "k-", lw=1.2, label="filament")
            else:
                ax.plot(fil[:, 0], np.zeros(fil.shape[0]), "k-", lw=1.2, label="filament")
            ax.set_aspect("equal", adjustable="datalim")
            ax.set_xlabel("x")
            ax.set_ylabel(name)
            ax.set_title(f"{t_label}: x-{name} projection", fontsize=10)
    axes[0][0].legend(fontsize=8, loc="upper right")
    fig.colorbar(scatter, ax=axes, shrink=0.8, label="initial ring radius")
    fig.suptitle(f"tracers (fig. 5A,B): {_mixing_label(ds)}", fontsize=10)
    return fig


def msd_figure(ds: xr.Dataset):
    """Fig. 5C: MSD against q (log-log) with slope-1 and slope-2 guides and the fitted slope."""
    q = ds["q"].values[1:]
    msd = ds["msd"].values[1:]
    fig, ax = plt.subplots(figsize=(5.8, 4.5))
    ax.loglog(q, msd, "o", ms=3, label=r"$\langle\rho^2\rangle(q)$")
    if "msd_centred" in ds:
        centred = ds["msd_centred"].values[1:]
        slope_c = float(ds.attrs.get("msd_centred.slope", np.nan))
        ax.loglog(q, centred, "s", ms=2, mfc="none", color="tab:gray",
                  label=rf"about the mean drift (slope {slope_c:.2f})")  # fmt: skip
    if q.size:
        anchor_q, anchor_m = q[0], msd[0]
        ax.loglog(q, anchor_m * (q / anchor_q), "k--", lw=0.8, label="slope 1")
        ax.loglog(q, anchor_m * (q / anchor_q) ** 2, "k:", lw=0.8, label="slope 2")
    slope = float(ds.attrs.get("msd.slope", np.nan))
    if np.isfinite(slope):
        lo, hi = int(ds.attrs["msd.q_min"]), int(ds.attrs["msd.q_max"])
        qf = np.arange(lo, hi + 1)
        fit = np.exp(float(ds.attrs["msd.intercept"])) * qf**slope
        err = float(ds.attrs.get("msd.slope_boot_stderr", np.nan))
        label = f"fit q = {lo}..{hi}: slope {slope:.2f}"
        if np.isfinite(err):
            label += rf" $\pm$ {err:.2f}"
        ax.loglog(qf, fit, "-", color="tab:red", lw=1.5, label=label)
    ax.set_xlabel("q (cycles)")
    ax.set_ylabel(r"$\langle \rho^2 \rangle (qT)$")
    ax.set_title(f"MSD (fig. 5C)\n{_mixing_label(ds)}", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def cpdf_figure(ds: xr.Dataset):
    """CCDF P(|dX_c| >= x) of each displacement component with the fitted tails.

    In-plane components (x, y) on log-log axes, the out-of-plane one (z) on
    semi-log axes; both maximum-likelihood tails (power law and exponential)
    are drawn above their thresholds, scaled to the empirical tail fraction.
    """
    prob = ds["ccdf_probability"].values
    n_total = prob.size
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.3), squeeze=False)
    for ax, comp in zip(axes[0], ds["xyz"].values, strict=True):
        sel = ds.sel(xyz=comp)
        x = sel["ccdf_abs_displacement"].values
        ok = x > 0
        ax.plot(x[ok], prob[ok], ".", ms=2, color="tab:blue", label="data")
        frac = float(sel["tail_n"]) / n_total if n_total else np.nan
        alpha = float(sel["tail_power_law_exponent"])
        if np.isfinite(alpha):
            u = float(sel["tail_power_law_threshold"])
            xs = np.geomspace(u, x.max(), 50)
            err = float(sel["tail_power_law_exponent_stderr"])
            label = rf"power law $x^{{-{alpha:.2f} \pm {err:.2f}}}$"
            ax.plot(xs, frac * (xs / u) ** -alpha, "-", color="tab:red", label=label)
        rate = float(sel["tail_exponential_rate"])
        if np.isfinite(rate):
            u = float(sel["tail_exponential_threshold"])
            xs = np.linspace(u, x.max(), 50)
            err = float(sel["tail_exponential_rate_stderr"])
            label = rf"exp$(-\lambda x)$, $\lambda$ = {rate:.3g} $\pm$ {err:.2g}"
            ax.plot(xs, frac * np.exp(-rate * (xs - u)), "--", color="tab:green", label=label)
        if str(comp) == "z":
            ax.set_yscale("log")
            ax.ticklabel_format(axis="x", style="sci", scilimits=(-2, 3))
            ax.set_title("out of plane: |dZ|", fontsize=10)
        else:
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_title(f"in plane: |d{str(comp).upper()}|", fontsize=10)
        ax.set_xlabel(f"|d{comp}| per cycle")
        ax.set_ylabel(r"$P(|\Delta X| \geq x)$")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"CCDF of per-cycle displacements: {_mixing_label(ds)}", fontsize=10)
    fig.tight_layout()
    return fig


def drag_comparison_figure(ds: xr.Dataset):
    """Phases with local drag (left) and Rotne-Prager drag (right) at the same points."""
    from ..dynamics.phases import PHASES

    drags = list(ds["drag"].values)
    fig, axes = plt.subplots(1, len(drags), figsize=(5.2 * len(drags), 4), sharey=True)
    mub, sig = ds["mubar"].values, ds["sigma"].values
    for k, ax in enumerate(np.atleast_1d(axes)):
        codes = ds["phase_code"].values[k]
        periods = ds["period"].values[k]
        for code, phase in enumerate(PHASES):
            mask = codes == code
            if mask.any():
                marker, colour, label = PHASE_STYLE[phase]
                ax.scatter(mub[mask], sig[mask], marker=marker, c=colour, s=70, label=label)
        for x, y, c, p in zip(mub, sig, codes, periods, strict=True):
            if c == PHASES.index("periodic"):
                ax.annotate(str(int(p)), (x, y), xytext=(4, 4), textcoords="offset points")
        ax.set_xscale("log")
        ax.set_xlabel(r"$\bar\mu$")
        ax.set_title(f"{drags[k]} drag, N = {ds.attrs.get('spec.n_beads', '?')}")
        ax.grid(True, which="both", alpha=0.3)

    handles = {}
    for ax in np.atleast_1d(axes):
        ax.xaxis.set_minor_formatter(NullFormatter())  # minor labels of a short log axis collide
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(label, handle)
    np.atleast_1d(axes)[0].set_ylabel(r"$\sigma$")
    np.atleast_1d(axes)[-1].legend(
        list(handles.values()),
        list(handles),
        fontsize=8,
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
    )
    fig.tight_layout()
    return fig


# the orbit figures live in their own module; their names stay importable from here
from .orbit_figures import (  # noqa: E402, F401
    ENTRY_CLASS_COLOURS,
    ORBIT_TIME_COLOURS,
    branch_figure,
    continuation_figure,
    leading_period_figure,
    orbit_figure,
    table2_classes_figure,
)
