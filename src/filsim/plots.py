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
