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
