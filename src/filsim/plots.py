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


def save_figure(fig, *paths) -> None:
    """Save ``fig`` to each path (format from the suffix), atomically, and close it."""
    for path in paths:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
        os.close(fd)
        try:
            fig.savefig(tmp, dpi=150, bbox_inches="tight")
            os.replace(tmp, path)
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
    fig, axes = plt.subplots(1, len(cases), figsize=(4.6 * len(cases), 4.2), squeeze=False)
    markers = "os^vD<>p*h"
    for ax, case in zip(axes[0], cases, strict=True):
        sub = ds.sel(case=case)
        for k, method in enumerate(ds["method"].values):
            row = sub.sel(method=method)
            ok = np.isfinite(row["error_half"].values) & np.isfinite(row["wall_time"].values)
            if not ok.any():
                continue
            ax.loglog(
                row["wall_time"].values[ok],
                row["error_half"].values[ok],
                marker=markers[k % len(markers)],
                label=str(method),
            )
        ax.axhline(1e-6, color="grey", lw=0.8, ls=":")
        amp = float(sub["amplification_period"])
        ax.set_title(
            rf"$\bar\mu$ = {float(sub['mubar']):.3g}, warm {int(sub['warm_periods'])} T"
            f"\namplification over T: {amp:.2g}",
            fontsize=9,
        )
        ax.set_xlabel("wall time per period [s]")
        ax.set_ylabel("max bead error at T/2")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.suptitle("work-precision (tolerance ladder rtol = atol; reference rodas4 at 1e-11)")
    fig.tight_layout()
    return fig


def spatial_figure(ds: xr.Dataset):
    """Theta after one period and cost per period against the number of beads."""
    n = ds["n_beads"].values
    fig, (ax_t, ax_c) = plt.subplots(1, 2, figsize=(9.5, 4))
    ax_t.semilogx(n, ds["theta"].values, "o-", base=2)
    ax_t.set_xlabel("N (beads)")
    ax_t.set_ylabel(r"$\Theta$ at t = T [rad]")
    ax_t.set_title("spatial convergence of Theta")
    ax_c.loglog(n, ds["wall_time"].values, "o-", base=2, label="measured")
    guide = ds["wall_time"].values[0] * n / n[0]
    ax_c.loglog(n, guide, "k--", lw=0.8, base=2, label="slope 1 (linear in N)")
    ax_c.set_xlabel("N (beads)")
    ax_c.set_ylabel("wall time per period [s]")
    ax_c.set_title(f"cost per period, tol {float(ds.attrs['tol']):g}")
    ax_c.legend(fontsize=8)
    for ax in (ax_t, ax_c):
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return fig


def stiffness_figure(ds: xr.Dataset):
    """Steps per period against mubar for each method at one tolerance."""
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    mubar = ds["mubar"].values
    for method in ds["method"].values:
        steps = ds["n_steps"].sel(method=method).values.astype(float)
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
    from .phases import PHASES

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
