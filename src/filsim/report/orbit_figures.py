"""The figures of periodic orbits: table II entry by entry, fig. 2B, fig. 3A-B, a
continuation and the branches of a sigma column.

Dataset(s) or CSV tables in, matplotlib Figure out; nothing is computed here beyond
selecting and arranging what the inputs hold (:func:`filsim.report.figures.save_figure`
writes them).
"""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402
from matplotlib.ticker import NullFormatter  # noqa: E402


def _read_entries(entries_csv: str) -> list[dict]:
    """Rows of ``table2_entries.csv``
    (:func:`filsim.report.table2_entries.write_table2_entries`)."""
    import csv as _csv

    with open(entries_csv) as stream:
        rows = list(_csv.DictReader(stream))
    for row in rows:
        row["mubar"] = float(row["mubar"])
        row["sigma"] = float(row["sigma"])
        row["period"] = int(row["period"])
        row["in_paper"] = int(row["in_paper"])
        row["paper_star"] = int(row["paper_star"])
    return rows


def _entry_style_class(row) -> str:
    """The class an entry is drawn with: a confirmed period 1 split by its shape, as
    :func:`filsim.report.table2_entries.entry_class_counts` counts it."""
    from .table2_entries import CONFIRMED

    name = row["class"]
    if name == CONFIRMED and row["period"] == 1 and row.get("shape"):
        name += ", buckled" if "buckled" in row["shape"] else ", straight fixed point"
    return name


# class of a table II entry -> colour (tables.ENTRY_CLASSES, confirmed split by shape)
ENTRY_CLASS_COLOURS = {
    "confirmed": "darkgreen",
    "confirmed, buckled": "tab:green",
    "confirmed, straight fixed point": "tab:olive",
    "converged to a shorter period": "tab:orange",
    "near return only": "gold",
    "no near return": "tab:red",
    "not searched": "0.75",
}

# the legend's names where the class's own needs its scope said: the table's
# "confirmed" holds the periods above 1, which the table does not split by shape
ENTRY_CLASS_LABELS = {
    "confirmed": "confirmed, period > 1",
    "confirmed, buckled": "confirmed, period 1, buckled",
    "confirmed, straight fixed point": "confirmed, period 1, straight fixed point",
}


def table2_classes_figure(entries_csv: str):
    """Table II entry by entry: cells (sigma, mubar) by periods, coloured by class.

    One panel per sigma; rows are mubar, the abscissa the period (log scale).
    Filled squares are the paper's entries, open ones the periods confirmed here
    that the paper does not list; a star at the left marks the cells the paper
    stars. The legend counts each class (paper, new).
    """

    rows = _read_entries(entries_csv)
    sigmas = sorted({r["sigma"] for r in rows}) or [np.nan]
    mubars = sorted({r["mubar"] for r in rows})
    row_of = {mu: k for k, mu in enumerate(mubars)}
    fig, axes = plt.subplots(
        1, len(sigmas), figsize=(4.0 * len(sigmas) + 2.5, 0.32 * max(len(mubars), 4) + 1.8),
        sharey=True, squeeze=False,
    )  # fmt: skip
    axes = axes[0]
    counts: dict[str, list[int]] = {}
    for row in rows:
        counts.setdefault(_entry_style_class(row), [0, 0])[0 if row["in_paper"] else 1] += 1
    periods = [r["period"] for r in rows] or [1]
    for ax, sigma in zip(axes, sigmas, strict=True):
        mine = [r for r in rows if r["sigma"] == sigma]
        for row in mine:
            colour = ENTRY_CLASS_COLOURS.get(_entry_style_class(row), "k")
            y = row_of[row["mubar"]]
            if row["in_paper"]:
                ax.scatter(row["period"], y, marker="s", s=34, c=colour, edgecolors="k",
                           linewidths=0.4, zorder=3)  # fmt: skip
            else:
                ax.scatter(row["period"], y, marker="s", s=34, facecolors="none",
                           edgecolors=colour, linewidths=1.5, zorder=3)  # fmt: skip
        for mu in {r["mubar"] for r in mine if r["paper_star"]}:
            ax.annotate("*", (0.68, row_of[mu]), ha="center", va="center", fontsize=11)
        ax.set_xscale("log")
        ax.set_xlim(0.6, max(periods) * 1.25)
        ticks = [p for p in (1, 2, 3, 4, 6, 8, 12, 24, 48, 96) if p <= max(periods) * 1.25]
        ax.set_xticks(ticks)
        ax.set_xticklabels([str(p) for p in ticks])
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("period p")
        ax.set_title(rf"$\sigma$ = {sigma:g}", fontsize=10)
        ax.grid(True, which="major", alpha=0.3)
    axes[0].set_yticks(range(len(mubars)))
    axes[0].set_yticklabels([f"{mu:.3g}" for mu in mubars])
    axes[0].set_ylim(-0.7, len(mubars) - 0.3)
    axes[0].set_ylabel(r"$\bar\mu$")
    handles = []
    for name, colour in ENTRY_CLASS_COLOURS.items():
        if name not in counts:
            continue
        paper, new = counts[name]
        handles.append(
            plt.Line2D(
                [],
                [],
                ls="",
                marker="s",
                ms=7,
                mfc=colour,
                mec="k",
                mew=0.4,
                label=f"{ENTRY_CLASS_LABELS.get(name, name)} ({paper} paper, {new} new)",
            )  # fmt: skip
        )
    handles.append(plt.Line2D([], [], ls="", marker="s", ms=7, mfc="none", mec="0.3", mew=1.5,
                              label="open: confirmed here, not in the paper"))  # fmt: skip
    axes[-1].legend(handles=handles, fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    fig.suptitle(
        "table II entry by entry (filled: the paper's entries; *: cells the paper stars). "
        "Near return: closest return below 2e-2,\nthe acceptance of the authors' public code "
        "(FlexibleFilament), not of the paper's text; confirmed: residual <= 1e-9, minimal period",
        fontsize=9,
    )
    fig.tight_layout()
    return fig


def _lead_colour(period: int) -> str:
    """Colour of a leading period by its place in Sharkovskii's order."""
    if period == 3:
        return "tab:purple"
    odd = period >> ((period & -period).bit_length() - 1)
    if period == 1:
        return "tab:blue"
    if odd == 1:
        return "tab:green"  # a power of two
    return "tab:red" if period % 2 else "tab:orange"


def leading_period_figure(entries_csv: str):
    """Fig. 2B: the leading period (first in Sharkovskii's order) at each cell.

    Top: as the paper lists it (:data:`filsim.report.tables.PAPER_TABLE2`,
    all 48 cells); bottom: as confirmed here, from the classified entries of
    ``table2_entries.csv`` (class ``confirmed``: residual <= 1e-9 at the minimal
    period), on the same axes. Where only the straight fixed point confirms
    period 1 the marker is open ("1s"); a black ring marks a cell whose two
    leading periods agree; x: searched, nothing confirmed.
    """
    from ..orbits.sharkovskii import leading_period
    from .table2_entries import CONFIRMED
    from .tables import PAPER_TABLE2

    rows = _read_entries(entries_csv)
    paper = {key: list(value[0]) for key, value in PAPER_TABLE2.items()}
    ours: dict[tuple[float, float], list[int]] = {}
    straight_only: dict[tuple[float, float], bool] = {}
    for row in rows:
        key = (row["mubar"], row["sigma"])
        ours.setdefault(key, [])
        if row["class"] == CONFIRMED:
            ours[key].append(row["period"])
            if row["period"] == 1:
                straight_only[key] = "buckled" not in (row.get("shape") or "buckled")

    def paper_lead(mubar, sigma):
        for (mu, sg), periods in paper.items():
            if abs(mu - mubar) <= 5e-3 * mu and abs(sg - sigma) <= 1e-9:
                return leading_period(periods)
        return None

    fig, (ax_paper, ax_ours) = plt.subplots(2, 1, figsize=(9, 6.4), sharex=True, sharey=True)
    for (mubar, sigma), periods in paper.items():
        lead = leading_period(periods)
        ax_paper.scatter(mubar, sigma, s=110, c=_lead_colour(lead))
        ax_paper.annotate(str(lead), (mubar, sigma), ha="center", va="center",
                          fontsize=7 if lead < 100 else 5.5, color="w")  # fmt: skip
    agree = 0
    for (mubar, sigma), periods in ours.items():
        lead = leading_period(periods)
        if lead == 0:
            ax_ours.scatter(mubar, sigma, marker="x", c="0.5", s=50)
            continue
        same = paper_lead(mubar, sigma) == lead
        agree += same
        straight = lead == 1 and straight_only.get((mubar, sigma), False)
        colour = _lead_colour(lead)
        ax_ours.scatter(
            mubar, sigma, s=110, c="w" if straight else colour, edgecolors=colour,
            linewidths=1.5, zorder=3,
        )  # fmt: skip
        if same:
            ax_ours.scatter(mubar, sigma, s=230, facecolors="none", edgecolors="k",
                            linewidths=1.2, zorder=2)  # fmt: skip
        ax_ours.annotate("1s" if straight else str(lead), (mubar, sigma), ha="center",
                         va="center", fontsize=7, color=colour if straight else "w",
                         zorder=4)  # fmt: skip
    ax_paper.set_title("as the paper lists it (table II; its solver's acceptance 2e-2)",
                       fontsize=10)  # fmt: skip
    ax_ours.set_title(
        f"as confirmed here (residual <= 1e-9, minimal period): {len(ours)} cells, the same "
        f"leading period at {agree} (ringed)\n1s: period 1 by the straight fixed point only; "
        "x: searched, nothing confirmed",
        fontsize=9,
    )
    for ax in (ax_paper, ax_ours):
        ax.set_xscale("log")
        ax.set_ylabel(r"$\sigma$")
        ax.grid(True, which="both", alpha=0.3)
        ax.margins(y=0.25)
    ax_ours.set_xlabel(r"$\bar\mu$")
    handles = [
        plt.Line2D([], [], ls="", marker="o", ms=8, mfc=c, mec=c, label=text)
        for c, text in (
            ("tab:purple", "3"),
            ("tab:red", "odd > 3"),
            ("tab:orange", "even, not a power of 2"),
            ("tab:green", "power of 2"),
            ("tab:blue", "1"),
        )
    ]
    ax_paper.legend(handles=handles, fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0),
                    title="leading period", title_fontsize=8)  # fmt: skip
    fig.suptitle("leading period in Sharkovskii's order 3 < 5 < ... < 6 < ... < 4 < 2 < 1 "
                 "(fig. 2B)", fontsize=10)  # fmt: skip
    fig.tight_layout()
    return fig


# the paper's colours for t = 0, T, 2T (blue, orange, green), then on through tab10
ORBIT_TIME_COLOURS = [f"C{k}" for k in range(10)]


def _draw_theta_construction(ax, pos, length):
    """Theta on ``pos`` (N, 2), scaled by ``length``: the end-to-end vector from bead 0 to
    bead N-1, the tangent (last bond) at bead N-1, and the angle between them."""
    from .. import shape

    top, bottom = pos[-1], pos[0]
    e = top - bottom
    u = pos[-1] - pos[-2]
    e_hat, u_hat = e / np.linalg.norm(e), u / np.linalg.norm(u)
    theta = float(shape.theta(pos * length))
    ax.annotate("", xy=top, xytext=bottom, arrowprops={"arrowstyle": "->", "color": "k",
                "lw": 1.0, "ls": "--", "shrinkA": 0, "shrinkB": 0})  # fmt: skip
    reach = 0.18
    ax.plot(*np.stack([top, top + reach * e_hat]).T, ":", color="k", lw=1.0)
    ax.annotate("", xy=top + reach * u_hat, xytext=top, arrowprops={"arrowstyle": "->",
                "color": "tab:red", "lw": 1.5, "shrinkA": 0, "shrinkB": 0})  # fmt: skip
    start = math.atan2(e_hat[1], e_hat[0])
    arc = start + np.linspace(0.0, theta, 30)
    radius = 0.11
    ax.plot(top[0] + radius * np.cos(arc), top[1] + radius * np.sin(arc), "-", color="tab:red",
            lw=1.0)  # fmt: skip
    mid = start + 0.5 * theta
    ax.annotate(
        rf"$\Theta$ = {theta:.3f}",
        top + 1.9 * radius * np.array([np.cos(mid), np.sin(mid)]),
        fontsize=8, color="tab:red", va="center", ha="right" if np.cos(mid) < 0 else "left",
    )  # fmt: skip
    where = "the top end" if top[1] >= bottom[1] else "bead N-1"
    ax.annotate(f"tangent at {where}", top + reach * u_hat, xytext=(5, 2),
                textcoords="offset points", fontsize=7, color="tab:red",
                ha="left" if u_hat[0] >= -0.3 else "right")  # fmt: skip
    ax.annotate("end-to-end vector", 0.5 * (top + bottom), xytext=(6, -10),
                textcoords="offset points", fontsize=7)  # fmt: skip
    return theta


def orbit_figure(cycles: xr.Dataset, prefer_period: int = 3):
    """Fig. 3A-B: one converged orbit in real space and in kappa(s) at t = 0, T, 2T, ...

    Real space in units of the filament's length L, each shape centred on its
    middle bead; t = kT in the paper's categorical colours (blue, orange, green,
    ...), the orbit's return t = pT dashed on top of t = 0. On the t = 0 shape,
    the construction of Theta: the end-to-end vector, the tangent at the top
    end (bead N-1) and the angle between them (:func:`filsim.shape.theta`).
    """
    from ..shape import positions_from_curvature

    ok = np.flatnonzero(cycles["success"].values.astype(bool))
    fig, (ax_r, ax_k) = plt.subplots(
        1, 2, figsize=(11, 4.8), gridspec_kw={"width_ratios": [1, 1.4]}
    )
    if ok.size == 0:
        for ax in (ax_r, ax_k):
            ax.text(0.5, 0.5, "no converged orbit", ha="center", va="center")
        return fig
    periods = cycles["period"].values[ok]
    pick = ok[np.argmin(np.abs(periods - prefer_period))]
    period = int(cycles["period"].values[pick])
    rest = float(cycles.attrs["derived.rest_length"])
    length = float(cycles.attrs.get("filament.length", rest * (cycles.sizes["joint"] + 1)))
    arc = cycles["joint"].values * rest / length
    first = None
    for k in range(period + 1):
        point = k % period
        kappa = cycles["curvature"].values[pick, point]
        bonds = cycles["bond_length"].values[pick, point]
        psi = float(cycles["orientation"].values[pick, point])
        pos = positions_from_curvature(kappa, rest, np.zeros(2), psi, bond_lengths=bonds)
        pos = (pos - pos[pos.shape[0] // 2]) / length
        colour = ORBIT_TIME_COLOURS[k % len(ORBIT_TIME_COLOURS)]
        style = "--" if k == period else "-"
        label = f"t = {k}T" if k else "t = 0"
        if k == period:
            label += " (on top of t = 0)"
        ax_r.plot(pos[:, 0], pos[:, 1], style, color=colour, label=label, lw=1.6 if k else 2.0)
        ax_k.plot(arc, kappa * length, style, color=colour, label=label)
        if k == 0:
            first = pos
    theta = _draw_theta_construction(ax_r, first, length)
    ax_r.margins(0.12)
    ax_r.set_aspect("equal", adjustable="datalim")
    ax_r.set_xlabel("x / L")
    ax_r.set_ylabel("y / L")
    ax_r.set_title(f"(A) period-{period} orbit in real space", fontsize=10)
    ax_k.set_xlabel("s / L")
    ax_k.set_ylabel(r"$\kappa L$")
    ax_k.set_title(f"(B) curvature; residual {float(cycles['residual'].values[pick]):.2g}, "
                   rf"$\Theta_0$ = {theta:.3f}", fontsize=10)  # fmt: skip
    ax_r.legend(fontsize=8, loc="lower left")
    ax_k.grid(True, alpha=0.3)
    fig.suptitle(
        rf"$\bar\mu$ = {float(cycles.attrs['derived.mubar']):.3g}, "
        rf"$\sigma$ = {float(cycles.attrs['flow.sigma']):g} (fig. 3A-B)",
        fontsize=10,
    )
    fig.tight_layout()
    return fig


def continuation_figure(ds: xr.Dataset):
    """A continuation in a parameter: Floquet multipliers, the one closest to 1, residuals,
    and where the orbit ends (shaded)."""
    name = ds.attrs.get("continuation.parameter", "parameter")
    values = ds[name].values
    mult = ds["floquet_real"].values + 1j * ds["floquet_imag"].values
    fig, (ax_m, ax_one, ax_r) = plt.subplots(1, 3, figsize=(14, 4.2))
    label = r"$\bar\mu$" if name == "mubar" else name
    real = np.abs(mult.imag) <= 1e-9 * np.maximum(np.abs(mult), 1.0)
    for k in range(mult.shape[1]):
        col = mult[:, k]
        ok = np.isfinite(col)
        on = ok & real[:, k]
        off = ok & ~real[:, k]
        ax_m.plot(values[on], col[on].real, "o", ms=4, color="C0")
        ax_m.plot(values[off], np.abs(col[off]), "s", ms=4, mfc="none", color="C1")
    ax_m.plot([], [], "o", color="C0", label=r"real $\lambda$")
    ax_m.plot([], [], "s", mfc="none", color="C1", label=r"$|\lambda|$, complex pair")
    ax_m.axhline(1.0, color="k", lw=0.8)
    # a fold shows as a real multiplier going to 1 (a Neimark-Sacker as a pair with |lambda| -> 1)
    if mult.size:
        dist_real = np.where(real & np.isfinite(mult), np.abs(mult - 1.0), np.inf).min(axis=1)
        dist_pair = np.where(~real & np.isfinite(mult), np.abs(np.abs(mult) - 1.0), np.inf).min(
            axis=1
        )
        for dist, style, text in (
            (dist_real, "o-", r"real: $\min|\lambda - 1|$"),
            (dist_pair, "s--", r"pairs: $\min||\lambda| - 1|$"),
        ):
            ok = np.isfinite(dist) & (dist > 0)
            if ok.any():
                ax_one.semilogy(values[ok], dist[ok], style, ms=4, mfc="none", label=text)
        ax_one.legend(fontsize=8)
    ax_r.semilogy(values, ds["residual"].values, "o-", ms=4, label="converged")
    failed = ds[f"failed_{name}"].values
    if failed.size:
        ax_r.semilogy(failed, ds["failed_residual"].values, "x", color="C3", label="failed")
    low, high = ds.attrs.get("continuation.end_low", ""), ds.attrs.get("continuation.end_high", "")
    title = f"period-{ds.attrs.get('continuation.period', '?')} orbit"
    if low != "" and high != "":
        for ax in (ax_m, ax_one, ax_r):
            ax.axvspan(float(low), float(high), color="C3", alpha=0.2, lw=0)
        ax_m.plot([], [], "s", color="C3", alpha=0.3, label="orbit ends")
        title += f", ends between {float(low):.5g} and {float(high):.5g}"
    for ax in (ax_m, ax_one, ax_r):
        ax.set_xlabel(label)
    ax_m.set_ylabel("Floquet multiplier")
    ax_m.legend(fontsize=8)
    ax_one.set_ylabel("distance of the multipliers from the unit circle")
    ax_r.set_ylabel(r"relative residual $|F|/|X|$")
    ax_r.legend(fontsize=8)
    sigma = ds.attrs.get("flow.sigma")
    if sigma is not None:
        title += rf", $\sigma$ = {float(sigma):g}"
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def branch_figure(branches: xr.Dataset, theta: xr.Dataset | None = None):
    """Branches of periodic orbits up a sigma column (``filsim.orbits.grid_branches``).

    Left: the orbit measure (Theta at the first period end) against mubar, a
    line per branch and a marker per point coloured by how many Floquet
    multipliers lie outside the unit circle (0: stable), the bifurcations
    marked and named, the branch's orbits converged at the grid rows it passed
    (stations) as open diamonds, the grid's rows dotted, over fig. 4's Theta at period
    ends (``theta``, grey) where given. Right: the moduli of the three leading
    multipliers. The starts that were not followed are listed with their
    reason.
    """
    fig, (ax, ax_m) = plt.subplots(1, 2, figsize=(13, 4.8), gridspec_kw={"width_ratios": [1.6, 1]})
    sigma = float(branches.attrs.get("branches.sigma", np.nan))
    if theta is not None:
        mub = np.repeat(theta["mubar"].values[:, None], theta.sizes["sample"], axis=1)
        ax.scatter(mub.ravel(), theta["theta"].values.ravel(), s=2, c="0.6", lw=0,
                   label=r"$\Theta$ at period ends of the runs (fig. 4)", zorder=1)  # fmt: skip
    grid = [float(v) for v in str(branches.attrs.get("branches.grid_mubar", "")).split(",") if v]
    for m in grid:
        for a in (ax, ax_m):
            a.axvline(m, color="0.8", lw=0.6, ls=":", zorder=0)
    mubar = branches["mubar"].values if "mubar" in branches else np.array([])
    owner = branches["point_branch"].values
    measure = branches["measure"].values
    unstable = branches["n_unstable"].values
    mult = np.abs(branches["floquet_real"].values + 1j * branches["floquet_imag"].values)
    styles = {0: ("tab:blue", "stable"), 1: ("tab:orange", "1 unstable multiplier")}
    for b in range(branches.sizes["branch"]):
        on = owner == b
        if not on.any():
            continue
        ax.plot(mubar[on], measure[on], "-", color="0.4", lw=0.8, zorder=2)
        for k in range(min(3, mult.shape[1])):
            ax_m.plot(mubar[on], mult[on, k], ".-", ms=3, lw=0.6, color=f"C{k}",
                      label=f"|multiplier {k + 1}|" if b == 0 else None)  # fmt: skip
    origins = [str(o) for o in branches["branch_origin"].values]
    firsts = [int(np.flatnonzero(owner == b)[0]) for b in range(branches.sizes["branch"])
              if (owner == b).any() and not origins[b].startswith("period doubling")]  # fmt: skip
    if firsts:
        # where each followed orbit of the grid starts: a column holds several branches
        ax.plot(mubar[firsts], measure[firsts], "s", ms=7, mfc="none", mec="k", mew=1.0,
                zorder=4, label="start (an orbit of the grid)")  # fmt: skip
    if branches.sizes.get("station", 0) and "station_mubar" in branches:
        # the branch's own orbits at the grid rows, against which a row's orbits are judged
        ax.scatter(branches["station_mubar"].values, branches["station_measure"].values,
                   marker="d", s=46, facecolors="none", edgecolors="tab:green", linewidths=1.1,
                   zorder=4, label="the branch converged at a grid row")  # fmt: skip
    # one class for 2 and more unstable multipliers (each count drawn once)
    for n_out in np.unique(np.minimum(unstable, 2)):
        colour, text = styles.get(int(n_out), ("tab:red", ">= 2 unstable multipliers"))
        sel = unstable >= 2 if n_out >= 2 else unstable == n_out
        ax.scatter(mubar[sel], measure[sel], s=14, c=colour, zorder=3, label=text)
    markers = {"fold": "v", "period doubling": "D", "torus": "*", "branch point": "X",
               "neutral saddle": "o"}  # fmt: skip
    if branches.sizes["bifurcation"]:
        at = branches["bifurcation_point"].values
        for j, kind in enumerate(branches["bifurcation_kind"].values):
            x = float(branches["bifurcation_mubar"].values[j])
            y = float(measure[at[j]])
            ax.scatter(x, y, marker=markers.get(str(kind), "P"), s=90, facecolors="none",
                       edgecolors="k", linewidths=1.3, zorder=4)  # fmt: skip
            low = float(branches["bifurcation_mubar_low"].values[j])
            high = float(branches["bifurcation_mubar_high"].values[j])
            # crossings close in mubar would stack their labels: step them apart
            ax.annotate(f"{kind}\n{low:.5g}-{high:.5g}", (x, y), xytext=(6, 6 - 22 * (j % 4)),
                        textcoords="offset points", fontsize=7)  # fmt: skip
    if not branches.sizes["branch"]:
        for a in (ax, ax_m):
            a.text(0.5, 0.5, "no branch followed", transform=a.transAxes, ha="center",
                   va="center", fontsize=11, color="0.3")  # fmt: skip
    notes, straight, duplicates = [], [], {}
    for s in range(branches.sizes.get("start", 0)):
        status = str(branches["start_status"].values[s])
        cycle = int(branches["start_cycle"].values[s])
        row_mubar = f"{float(branches['start_mubar'].values[s]):.4g}"
        where = f"mubar {row_mubar}, cycle {cycle}"
        if status.startswith("skipped: the straight"):
            straight.append(row_mubar)
        elif status == "skipped: duplicate":
            duplicates.setdefault(row_mubar, []).append(str(cycle))
        elif status != "followed":
            reason = str(branches["start_reason"].values[s])
            notes.append(f"{where}: {status}: {reason}" if cycle >= 0 else status)
    if straight:
        # one line for the family at every row, not one per row
        family = ("the straight fixed point (a family over the orientation, where the "
                  "arclength system is singular; not followed) at mubar ")  # fmt: skip
        notes.insert(0, family + ", ".join(straight))
    for row_mubar, cycles in duplicates.items():
        # seeds that converged to an orbit already taken at the row
        notes.insert(0, f"mubar {row_mubar}: cycles {', '.join(cycles)} skipped as duplicates "
                     "of a followed orbit (rotation by pi identified)")  # fmt: skip
    for b in range(branches.sizes["branch"]):
        notes.append(f"branch {b} (period {int(branches['branch_period'].values[b])}, "
                     f"{branches['branch_origin'].values[b]}): "
                     f"{branches['branch_message'].values[b]}")  # fmt: skip
    if notes:
        import textwrap

        wrapped = [textwrap.fill(note, 190, subsequent_indent="    ") for note in notes]
        fig.text(0.01, -0.01, "\n".join(wrapped), fontsize=7, va="top", ha="left")
    ax.set_xscale("log")
    ax.set_xlabel(r"$\bar\mu$")
    ax.set_ylabel(r"$\Theta$ [rad]")
    ax.set_title(rf"period-1 orbits followed along the $\sigma$ = {sigma:g} column", fontsize=10)
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(fontsize=7, loc="best")
    ax_m.axhline(1.0, color="k", lw=0.8)
    ax_m.set_xscale("log")
    ax_m.set_xlabel(r"$\bar\mu$")
    ax_m.set_ylabel("Floquet multiplier modulus")
    ax_m.set_title("leading multipliers (1: the unit circle)", fontsize=10)
    if ax_m.get_legend_handles_labels()[0]:
        ax_m.legend(fontsize=7)
    if mubar.size:
        # the grid rows' lines span the column; the branches may cover a small part of it
        for a in (ax, ax_m):
            a.set_xlim(float(mubar.min()) / 1.15, float(mubar.max()) * 1.15)
    for a in (ax, ax_m):
        low, high = a.get_xlim()
        if high > 10.0 * low:  # minor labels of a short log axis are its only labels
            a.xaxis.set_minor_formatter(NullFormatter())
        a.grid(True, which="major", alpha=0.3)
    fig.tight_layout()
    return fig
