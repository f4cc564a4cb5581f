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
from matplotlib.ticker import FuncFormatter, MaxNLocator, NullFormatter  # noqa: E402

from .mixing_figures import (  # noqa: E402, F401  (the mixing study's figures, re-exported)
    cpdf_figure,
    msd_figure,
    tracer_bench_figure,
    tracer_snapshot_figure,
    window_state_figure,
)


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
        # CPU time where the file has it: on a shared machine it is the fairer cost
        wall = sel["cpu_time" if "cpu_time" in sel else "wall_time"].values
        if "cost_exponent" in sel and np.isfinite(float(sel["cost_exponent"])):
            label = f"{label} (exponent {float(sel['cost_exponent']):.2f})"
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
    ax_c.set_ylabel(("CPU" if "cpu_time" in ds else "wall") + " time per period [s]")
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


def profile_figure(ds: xr.Dataset):
    """Where a period's CPU time goes (the step profile): left, ms per period in each
    kernel a step calls and in the rest of the step; right, each kernel's time per call,
    beside the kernels they replaced (two-pass blocks, banded)."""
    names = [str(c) for c in ds["component"].values]
    used = [c for c in names if np.isfinite(float(ds["calls_per_period"].sel(component=c)))]
    fig, (ax_p, ax_c) = plt.subplots(1, 2, figsize=(11, 3.8))
    labels = [*used, "step control"]
    values = [float(ds["time_per_period"].sel(component=c)) for c in used]
    values.append(float(ds["step_control_per_period"]))
    ax_p.barh(labels, values, color=["tab:blue"] * len(used) + ["tab:gray"])
    total = float(ds["cpu_time_per_period"])
    for k, v in enumerate(values):
        ax_p.text(v, k, f" {v:.2f} ms ({v / total:.0%})", va="center", fontsize=8)
    ax_p.set_xlabel("CPU time per period [ms]")
    ax_p.set_title(
        f"{ds.attrs['profile.method']} at tol {float(ds.attrs['profile.tol']):g}: "
        f"{total:.2f} ms per period, {float(ds['time_per_attempt']):.1f} us per attempt",
        fontsize=9,
    )
    ax_p.invert_yaxis()
    ax_p.set_xlim(0, max(values) * 1.45)
    per_call = [float(ds["time_per_call"].sel(component=c)) for c in names]
    colours = ["tab:blue" if c in used else "tab:orange" for c in names]
    ax_c.barh(names, per_call, color=colours)
    for k, v in enumerate(per_call):
        ax_c.text(v, k, f" {v:.2f}", va="center", fontsize=8)
    ax_c.set_xlabel("CPU time per call, alone [us] (orange: the kernels they replaced)")
    ax_c.invert_yaxis()
    ax_c.set_xlim(0, max(per_call) * 1.3)
    a = ds.attrs
    fig.suptitle(
        rf"where a step's time goes: $\bar\mu$ = {float(a['base.derived.mubar']):.3g}, "
        rf"$\sigma$ = {float(a['base.flow.sigma']):g}, N = {int(a['base.filament.n_beads'])}",
        fontsize=9,
    )
    fig.tight_layout()
    return fig


PHASE_STYLE = {
    # phase: (marker, colour, label); the paper's markers (fig. 2A's legend)
    "straight": ("o", "0.35", "straight"),
    "buckled": ("v", "tab:blue", "periodic, n = 1 (buckled)"),
    "periodic": ("h", "tab:olive", "periodic, other n (n written)"),
    "complex": ("*", "tab:red", "complex"),
    "complex_transient": ("D", "tab:orange", "complex transient"),
}
# periodic labels with a marker of their own in the paper
PERIOD_STYLE = {
    2: ("s", "tab:cyan", "periodic, n = 2"),
    3: ("<", "tab:purple", "periodic, n = 3"),
    4: (">", "tab:green", "periodic, n = 4"),
}
# the attractor periods' colours in fig. 4 (0: chaos)
PERIOD_COLOURS = {0: "k", 1: "tab:blue", 2: "tab:cyan", 3: "tab:purple", 4: "tab:green"}


def label_style(label: str) -> tuple[str, str, str]:
    """(marker, colour, legend text) of a phase label (``periodic-3``, ``complex``, ...)."""
    if label.startswith("periodic-"):
        period = int(label.split("-", 1)[1])
        return PERIOD_STYLE.get(period, PHASE_STYLE["periodic"])
    return PHASE_STYLE[label]


def _legend_order(label: str) -> int:
    order = ["straight", "buckled", "periodic-2", "periodic-3", "periodic-4"]
    return order.index(label) if label in order else (5 if label.startswith("periodic") else 6)


def _log_limits(values, pad: float = 1.25) -> tuple[float, float]:
    values = np.asarray(values, dtype=float)
    return float(values.min()) / pad, float(values.max()) * pad


def phase_diagram_figure(ds: xr.Dataset):
    """Fig. 2A: the consensus label of each (mubar, sigma) point with the paper's markers.

    ``ds``: :func:`filsim.dynamics.robustness.robustness_dataset`. A red ring
    marks a point whose runs disagree, with the number of runs whose label
    differs from the base run's beside it; a small black x beside a marker a
    point where a run crossed itself (the marker stays visible).
    """
    mub_values, sig_values = ds["mubar"].values, ds["sigma"].values
    sig, mub = np.meshgrid(sig_values, mub_values, indexing="ij")
    cons = ds["consensus"].values.astype(str)
    width = float(np.clip(0.32 * mub_values.size + 3.0, 7.0, 14.0))
    height = float(np.clip(0.45 * sig_values.size + 1.8, 3.2, 7.0))
    fig, ax = plt.subplots(figsize=(width, height))
    disagree = (ds["agree"].values == 0) & (ds["n_runs"].values > 0)
    if disagree.any():
        ax.scatter(
            mub[disagree],
            sig[disagree],
            s=230,
            facecolors="none",
            edgecolors="crimson",
            linewidths=1.3,
            zorder=2,
            label="runs disagree (number: runs that changed it)",
        )
        n_changed = ds["changed"].values.sum(axis=0)
        for i, j in zip(*np.nonzero(disagree), strict=True):
            ax.annotate(
                str(int(n_changed[i, j])),
                (mub[i, j], sig[i, j]),
                xytext=(6, -9),
                textcoords="offset points",
                fontsize=6,
                color="crimson",
            )
    for label in sorted({c for c in cons.ravel() if c}, key=lambda c: (_legend_order(c), c)):
        mask = cons == label
        marker, colour, text = label_style(label)
        ax.scatter(
            mub[mask],
            sig[mask],
            marker=marker,
            c=colour,
            s=55,
            label=text,
            zorder=3,
            edgecolors="k",
            linewidths=0.3,
        )
        if label.startswith("periodic-") and int(label.split("-")[1]) not in PERIOD_STYLE:
            for i, j in zip(*np.nonzero(mask), strict=True):
                ax.annotate(
                    label.split("-")[1],
                    (mub[i, j], sig[i, j]),
                    xytext=(5, 4),
                    textcoords="offset points",
                    fontsize=7,
                )
    crossing = ds["valid"].values == 0
    if crossing.any():
        ax.scatter(
            mub[crossing] * 1.09,
            sig[crossing] + 0.06 * _step(sig_values),
            marker="x",
            c="k",
            s=14,
            linewidths=0.8,
            zorder=4,
            label="a run crossed itself",
        )
    ax.set_xscale("log")
    ax.set_xlim(*_log_limits(mub_values))
    step = _step(sig_values)
    ax.set_ylim(float(sig_values.min()) - 0.6 * step, float(sig_values.max()) + 0.6 * step)
    ax.set_yticks(sig_values)
    ax.set_xlabel(r"$\bar\mu$")
    ax.set_ylabel(r"$\sigma$")
    robust = 100.0 * float(ds.attrs.get("robust_fraction", np.nan))
    ax.set_title(
        f"phase diagram (fig. 2A): consensus of {ds.sizes['variant']} runs per point "
        f"({', '.join(str(v) for v in ds['variant'].values)}); {robust:.0f} % agree",
        fontsize=9,
    )
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.grid(True, which="major", alpha=0.3)
    fig.tight_layout()
    return fig


def _step(values) -> float:
    values = np.unique(np.asarray(values, dtype=float))
    return float(np.min(np.diff(values))) if values.size > 1 else 0.5


def theta_map_figure(run: xr.Dataset, transient: int, show: int = 60):
    """Fig. 3C: Theta_n against n, and the return map Theta_{n+1}(Theta_n) with a cobweb.

    The orbit's points are drawn above the cobweb, so that a settled orbit
    shows as its points, not only as the cobweb's corners.
    """
    theta = np.asarray(run["theta"].values)[transient + 1 :]
    fig, (ax_n, ax_map) = plt.subplots(1, 2, figsize=(10, 4.2))
    n = np.arange(theta.size) + transient + 1
    ax_n.plot(n[-show:], theta[-show:], "o-", ms=3)
    ax_n.set_xlabel("n (period ends)")
    ax_n.set_ylabel(r"$\Theta_n$ [rad]")
    ax_n.set_title(r"$\Theta$ at period ends")
    web_x, web_y = [], []
    for a, b in zip(theta[-show:-1], theta[-show + 1 :], strict=False):
        web_x += [a, a, b]
        web_y += [a, b, b]
    ax_map.plot(web_x, web_y, "-", lw=0.6, color="tab:red", alpha=0.5, label="cobweb", zorder=2)
    ax_map.plot(
        theta[:-1],
        theta[1:],
        "o",
        ms=6,
        mfc="tab:blue",
        mec="k",
        mew=0.6,
        zorder=3,
        label=r"$(\Theta_n, \Theta_{n+1})$",
    )
    lo, hi = float(theta.min()), float(theta.max())
    pad = 0.05 * (hi - lo + 1e-12)
    ax_map.plot([lo - pad, hi + pad], [lo - pad, hi + pad], "k--", lw=0.8, zorder=1)
    ax_map.set_xlabel(r"$\Theta_n$")
    ax_map.set_ylabel(r"$\Theta_{n+1}$")
    ax_map.set_title("return map")
    ax_map.legend(fontsize=8)
    fig.suptitle(_param_label(run), fontsize=10)
    fig.tight_layout()
    return fig


def _period_colour(period: int) -> str:
    return PERIOD_COLOURS.get(int(period), "tab:brown")


def _bifurcation_scatter(ax, ds: xr.Dataset, size: float, alpha: float) -> None:
    keep = int(ds.attrs.get("keep", ds.sizes["sample"]))
    theta = ds["theta"].values[:, -keep:]
    mub = np.repeat(ds["mubar"].values[:, None], theta.shape[1], axis=1)
    periods = ds["attractor_period"].values
    # one legend entry per colour: the periods without a colour of their own share one
    by_colour: dict[str, list[int]] = {}
    for period in sorted(set(int(p) for p in periods)):
        by_colour.setdefault(_period_colour(period), []).append(period)
    for colour, group in by_colour.items():
        rows = np.isin(periods, group)
        if group == [0]:
            text = "chaos"
        elif len(group) == 1:
            text = f"period {group[0]}"
        else:
            listed = ", ".join(map(str, group[:6])) + (", ..." if len(group) > 6 else "")
            text = f"periods {listed} ({int(rows.sum())} values)"
        ax.scatter(
            mub[rows].ravel(),
            theta[rows].ravel(),
            s=size,
            c=colour,
            alpha=alpha,
            lw=0,
            rasterized=True,
            label=text,
        )
    ax.set_xscale("log")
    ax.set_ylabel(r"$\Theta$ [rad]")
    ax.grid(True, which="both", alpha=0.25)


def bifurcation_figure(
    ds: xr.Dataset,
    zoom: xr.Dataset | None = None,
    phases: xr.Dataset | None = None,
    window: dict | None = None,
):
    """Fig. 4: Theta at period ends after the transient against mubar.

    ``ds``: :func:`filsim.dynamics.bifurcation.bifurcation_dataset`; points
    coloured by the period each run ends on (black: chaos). ``phases``: the
    phase grid (:func:`filsim.dynamics.robustness.robustness_dataset`); its
    consensus at this sigma is drawn along the axis with fig. 2A's markers.
    ``zoom``: a second, denser range, drawn below with the window's edges
    (``window``: :func:`filsim.dynamics.bifurcation.window_edges`) shaded.
    """
    from ..dynamics.bifurcation import PAPER_PERIODS

    sigma = float(ds.attrs["flow.sigma"])
    rows = [4.0, 0.45] + ([3.2] if zoom is not None else [])
    fig = plt.figure(figsize=(11, 3.0 + sum(rows) * 0.9))
    grid = fig.add_gridspec(len(rows), 1, height_ratios=rows, hspace=0.08 if zoom is None else 0.3)
    ax = fig.add_subplot(grid[0])
    _bifurcation_scatter(ax, ds, size=1.5, alpha=0.35)
    ax.set_xlim(*_log_limits(ds["mubar"].values, 1.1))
    found = sorted({int(p) for p in ds["attractor_period"].values if p > 0})
    chaos = int((ds["attractor_period"].values == 0).sum())
    ax.set_title(
        rf"bifurcation diagram (fig. 4), $\sigma$ = {sigma:g}, {ds.sizes['mubar']} values of "
        rf"$\bar\mu$: paper: periods {', '.join(map(str, PAPER_PERIODS))} and chaos; "
        f"here: periods {', '.join(map(str, found)) or 'none'}, chaos at {chaos} values",
        fontsize=9,
    )
    ax.tick_params(labelbottom=False)
    handles, labels = ax.get_legend_handles_labels()
    legend = ax.legend(
        handles, labels, fontsize=7, loc="upper left", bbox_to_anchor=(1.005, 1), markerscale=5
    )
    for handle in legend.legend_handles:
        handle.set_alpha(1.0)
    strip = fig.add_subplot(grid[1], sharex=ax)
    strip.set_yticks([])
    strip.set_ylim(-0.5, 0.5)
    if phases is not None and sigma in set(float(s) for s in phases["sigma"].values):
        col = phases.sel(sigma=sigma)
        for mubar, label, agree in zip(
            col["mubar"].values,
            col["consensus"].values.astype(str),
            col["agree"].values,
            strict=True,
        ):
            if not label:
                continue
            marker, colour, _ = label_style(label)
            strip.scatter(
                [mubar],
                [0.0],
                marker=marker,
                c=colour,
                s=40,
                edgecolors="k",
                linewidths=0.3,
                zorder=3,
            )
            if not agree:
                strip.scatter(
                    [mubar],
                    [0.0],
                    s=140,
                    facecolors="none",
                    edgecolors="crimson",
                    linewidths=1.0,
                    zorder=2,
                )
        strip.set_ylabel("fig. 2A", rotation=0, ha="right", va="center", fontsize=8)
    strip.set_xlabel(r"$\bar\mu$")
    strip.grid(True, axis="x", which="both", alpha=0.25)
    if zoom is not None:
        az = fig.add_subplot(grid[2])
        _bifurcation_scatter(az, zoom, size=3.0, alpha=0.45)
        az.set_xlim(*_log_limits(zoom["mubar"].values, 1.02))
        # a range inside one decade: linear ticks at round values, labelled
        lo_z, hi_z = az.get_xlim()
        ticks = MaxNLocator(nbins=8).tick_values(lo_z, hi_z)
        az.set_xticks([x for x in ticks if lo_z <= x <= hi_z])
        az.xaxis.set_major_formatter(FuncFormatter(lambda x, _pos: f"{x:.3g}"))
        az.xaxis.set_minor_formatter(NullFormatter())
        az.set_xlabel(r"$\bar\mu$ (zoom)")
        title = f"zoom: {zoom.sizes['mubar']} values"
        if window:
            for lo, hi in ((window["below"], window["first"]), (window["last"], window["above"])):
                if np.isfinite(lo) and np.isfinite(hi):
                    az.axvspan(lo, hi, color="tab:purple", alpha=0.2, lw=0)
            kind = (
                f"window of period {window['target']} and its multiples"
                if window.get("multiples")
                else f"period-{window['target']} window"
            )
            gaps = (
                f", {window['gaps']} of its values on chaos or other periods"
                if window.get("gaps")
                else ""
            )
            title += (
                f"; {kind} from {window['first']:.4g} to {window['last']:.4g} "
                f"({window['count']} values{gaps}; edges shaded: opens between "
                f"{window['below']:.4g} and {window['first']:.4g}, ends between "
                f"{window['last']:.4g} and {window['above']:.4g})"
            )
        az.set_title(title, fontsize=8)
        handles, labels = az.get_legend_handles_labels()
        legend = az.legend(
            handles, labels, fontsize=7, loc="upper left", bbox_to_anchor=(1.005, 1), markerscale=4
        )
        for handle in legend.legend_handles:
            handle.set_alpha(1.0)
    return fig


def theta_return_map_figure(ds: xr.Dataset, count: int = 4, bins: int = 40):
    """Theta_{n+1} against Theta_n at up to ``count`` complex points of the bifurcation scan.

    Each panel's title gives :func:`filsim.dynamics.bifurcation.explained_fraction`:
    1 for a one-dimensional map, about 0 for independent values.
    """
    from ..dynamics.bifurcation import explained_fraction, return_map_picks

    picks = return_map_picks(ds, count)
    ncols = max(len(picks), 1)
    fig, axes = plt.subplots(1, ncols, figsize=(3.4 * ncols, 3.6), squeeze=False)
    if not picks:
        axes[0][0].text(0.5, 0.5, "no complex point in the scan", ha="center", va="center")
    for ax, k in zip(axes[0], picks, strict=False):
        theta = ds["theta"].values[k]
        theta = theta[np.isfinite(theta)]
        share = explained_fraction(theta, bins)
        ax.plot(theta[:-1], theta[1:], ".", ms=2.5, alpha=0.6, color="k")
        lo, hi = float(theta.min()), float(theta.max())
        ax.plot([lo, hi], [lo, hi], "--", color="0.5", lw=0.8)
        ax.set_aspect("equal", adjustable="datalim")
        ax.xaxis.set_major_locator(MaxNLocator(nbins=5))  # narrow panels: labels must not touch
        ax.set_xlabel(r"$\Theta_n$")
        ax.set_title(
            rf"$\bar\mu$ = {float(ds['mubar'].values[k]):.3g}: {theta.size} period ends" + "\n"
            rf"explained by $\Theta_n$: {share:.2f}",
            fontsize=8,
        )
    axes[0][0].set_ylabel(r"$\Theta_{n+1}$")
    fig.suptitle(
        rf"$\Theta$ return map in the chaotic regime, $\sigma$ = {float(ds.attrs['flow.sigma']):g}"
        " (a one-dimensional map would be a curve)",
        fontsize=9,
    )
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

    fig.tight_layout()
    return fig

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
    ENTRY_CLASS_LABELS,
    ORBIT_TIME_COLOURS,
    branch_figure,
    continuation_figure,
    leading_period_figure,
    orbit_figure,
    table2_classes_figure,
)
