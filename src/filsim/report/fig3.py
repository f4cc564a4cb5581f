"""``docs/orbits-fig3.md`` and its figure, written from the study of
:func:`filsim.studies.fig3.fig3_study_to_file` (every number on the page comes
from that file, or from the run files named for the comparison), and the command
line: ``python -m filsim.report.fig3 STUDY.nc --markdown PAGE.md --figure FIG.png``."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

STRAIGHT_KAPPA_L = 1.0  # largest |kappa| L below which a period end counts as straight here


def _first_settled(values, below: float) -> int | None:
    """First index from which ``values`` stay below ``below`` to the end (None: never)."""
    above = np.flatnonzero(~(np.asarray(values) < below))
    if above.size == 0:
        return 0
    last = int(above[-1])
    return last + 1 if last + 1 < len(values) else None


def _longest_run(mask) -> tuple[int, int]:
    """(length, start) of the longest run of True in ``mask``."""
    best, start, run, run_start = 0, -1, 0, 0
    for i, flag in enumerate(mask):
        if flag:
            if run == 0:
                run_start = i
            run += 1
            if run > best:
                best, start = run, run_start
        else:
            run = 0
    return best, start


def orientation_cycles(orientation, start: int, drop: float = 0.8, window: int = 50):
    """Slow rises and fast falls of the orientation [deg] from index ``start`` on.

    A fall is a drop of more than ``drop`` degrees within ``window`` period ends; the
    period ends between falls are the slow stretches. Returns ``(falls, stretches,
    rise_rate)``: the indices where each fall begins, the lengths of the stretches
    between them, and the median rate of rise [deg per period] over those stretches.
    """
    angle = np.asarray(orientation, dtype=np.float64)
    falls = []
    k = int(start)
    while k + window < angle.size:
        ahead = angle[k : k + window]
        if angle[k] - ahead.min() > drop and angle[k] >= ahead.max() - 1e-12:
            falls.append(k)
            k += window
        else:
            k += 1
    stretches = np.diff([int(start)] + falls) if falls else np.array([], dtype=int)
    rates = []
    for lo, hi in zip([int(start)] + falls[:-1], falls, strict=True):
        seg = angle[lo + window : hi]
        if seg.size > 10:
            rates.append(np.polyfit(np.arange(seg.size), seg, 1)[0])
    return falls, stretches, float(np.median(rates)) if rates else np.nan


def _fmt_mult(real, imag, n=6) -> str:
    out = []
    for re_, im_ in list(zip(real, imag, strict=True))[:n]:
        out.append(f"{re_:.5g}" if abs(im_) < 1e-9 else f"{re_:.5g} +- {abs(im_):.5g}i")
    # a conjugate pair appears twice; keep one
    kept = []
    for item in out:
        if item not in kept:
            kept.append(item)
    return ", ".join(kept)


def _ndf_measures(run_paths):
    from ..orbits.attractor import _trajectory, shape_measures
    from ..orbits.maps import ShapeMap

    positions, scene, _ = _trajectory(run_paths)
    fmap = ShapeMap(scene, jvp_method="fd")
    states = fmap.states(positions)
    return shape_measures(fmap, states), scene


def fig3_figure(ds, ndf=None):
    """Four panels: the shape and orientation at period ends, the distances to the
    period-1 orbit, the closest returns, the cloud in the orbit's leading directions."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = ds["period_end"].values
    fig, axes = plt.subplots(2, 3, figsize=(17, 8.5))
    ax_s, ax_d, ax_w = axes[0]
    ax_r, ax_p, ax_l = axes[1]
    ax_s.semilogy(n, ds["kappa_L_max"].values, ".", ms=1.5, color="C0",
                  label=f"{ds.attrs['fig3.integrator']}")  # fmt: skip
    if ndf is not None:
        ax_s.semilogy(np.arange(ndf[0]["kappa_L_max"].size), ndf[0]["kappa_L_max"], ".", ms=1.0,
                      color="C2", alpha=0.6,
                      label=f"ndf rtol {ndf[1].integrator.rtol:g}")  # fmt: skip
    ax_s.axhline(STRAIGHT_KAPPA_L, color="k", lw=0.6, ls=":")
    ax_s.set_xlabel("period end n")
    ax_s.set_ylabel(r"largest $|\kappa| L$ at $t = nT$")
    ax_o = ax_s.twinx()
    ax_o.plot(n, ds["orientation"].values, "-", lw=0.8, color="C3")
    if ndf is not None:
        ax_o.plot(np.arange(ndf[0]["orientation"].size), ndf[0]["orientation"], "-", lw=0.6,
                  color="C1", alpha=0.7)  # fmt: skip
    ax_o.set_ylabel("end-to-end orientation [deg] (lines)", color="C3")
    ax_s.legend(fontsize=8, loc="lower left", markerscale=6)
    ax_s.set_title("shape and orientation at period ends", fontsize=10)

    ax_d.semilogy(n, ds["distance_orbit_state"].values, "-", lw=0.7,
                  label=r"all unknowns $|z_n - z^*|/|z^*|$")  # fmt: skip
    ax_d.semilogy(n, ds["distance_orbit_curvature"].values, "-", lw=0.7,
                  label=r"curvature $|\kappa_n - \kappa^*|/|\kappa^*|$")  # fmt: skip
    ax_d.semilogy(n, ds["distance_straight_state"].values, "-", lw=0.7,
                  label="all unknowns, to the straightened state")  # fmt: skip
    ax_d.axhline(1e-2, color="k", lw=0.6, ls=":")
    ax_d.set_xlabel("period end n")
    ax_d.set_ylabel("relative distance")
    ax_d.set_title(rf"distance to the period-1 orbit solved at $\bar\mu$ = "
                   f"{float(ds.attrs['fig3.param.orbit_mubar']):.5g}", fontsize=10)  # fmt: skip
    ax_d.legend(fontsize=8)

    q = ds["return_period"].values
    ax_r.semilogy(q, ds["closest_return_curvature"].values, "o-", ms=3,
                  label="curvature (the paper's norm)")  # fmt: skip
    ax_r.semilogy(q, ds["closest_return_state"].values, "s-", ms=3, label="all unknowns")
    ax_r.axhline(2e-2, color="k", lw=0.6, ls=":", label="2e-2 (FlexibleFilament's acceptance)")
    ax_r.set_xlabel("p")
    ax_r.set_ylabel(r"$\min_n |x_{n+p} - x_n| / |x_n|$")
    ax_r.set_title(f"closest returns after the first {int(ds.attrs['fig3.param.transient'])} "
                   "period ends", fontsize=10)  # fmt: skip
    ax_r.legend(fontsize=8)

    coords = ds["floquet_coordinate"].values
    labels = [str(v) for v in ds["direction"].values]
    settled = _first_settled(ds["kappa_L_max"].values, STRAIGHT_KAPPA_L)
    keep = n >= (settled if settled is not None else int(ds.attrs["fig3.param.transient"]))
    sc = ax_p.scatter(coords[keep, 0], coords[keep, 1], c=n[keep], s=3, cmap="viridis", lw=0)
    ax_p.plot([0], [0], "r+", ms=14, mew=2, label="the period-1 orbit")
    fig.colorbar(sc, ax=ax_p, label="period end n")
    ax_p.set_xlabel(f"coordinate along {labels[0]}")
    ax_p.set_ylabel(f"coordinate along {labels[1]}")
    ax_p.set_title(f"period ends from {int(n[keep][0])} on, in the orbit's two leading Floquet "
                   "directions", fontsize=10)  # fmt: skip
    ax_p.legend(fontsize=8)
    if "within_kappa_L_max" in ds:
        phase = ds["within_phase"].values
        for k, case in enumerate(ds["within_case"].values):
            style = "k-" if str(case) == "orbit" else "-"
            label = (f"the orbit (mubar {float(ds.attrs['fig3.param.orbit_mubar']):.5g})"
                     if str(case) == "orbit" else f"from {case}")  # fmt: skip
            ax_w.semilogy(phase, ds["within_kappa_L_max"].values[k], style, lw=1.2, label=label)
        ax_w.set_xlabel("t / T within one period")
        ax_w.set_ylabel(r"largest $|\kappa| L$")
        ax_w.set_title("the shape inside a period", fontsize=10)
        ax_w.legend(fontsize=8)
    if "tangent_log_growth" in ds:
        logs = ds["tangent_log_growth"].values
        k = ds["tangent_period"].values
        ax_l.plot(k, logs, ".", ms=3, color="0.5", label=r"$\ln |DP(z_n) v_n|$")
        ax_l.plot(k, np.cumsum(logs) / np.arange(1, logs.size + 1), "-", color="C0",
                  label="running mean (tangent map)")  # fmt: skip
        lead = float(
            np.hypot(ds["orbit_floquet_real"].values[0], ds["orbit_floquet_imag"].values[0])
        )
        ax_l.axhline(np.log(lead), color="C3", ls="--", lw=1,
                     label=f"ln {lead:.4g}: the orbit's unstable multiplier")  # fmt: skip
        ax_l.axhline(0.0, color="k", lw=0.6)
        for j in range(ds.sizes["lyapunov"]):
            start = int(ds["lyapunov_start"].values[j])
            if start < int(k[0]) - 100:
                continue
            ax_l.errorbar(start + 0.5 * int(ds["lyapunov_periods"].values[j]),
                          ds["lyapunov_exponent"].values[j], ds["lyapunov_stderr"].values[j],
                          fmt="s", ms=5, capsize=3,
                          label=f"two trajectories, eps {float(ds['lyapunov_eps'].values[j]):g}, "
                                f"{int(ds['lyapunov_periods'].values[j])} periods")  # fmt: skip
        ax_l.set_xlabel("period end n")
        ax_l.set_ylabel("growth per period")
        ax_l.set_title("Lyapunov exponent of the late trajectory", fontsize=10)
        ax_l.legend(fontsize=7)
    for ax in (ax_s, ax_d, ax_r, ax_p, ax_w, ax_l):
        ax.grid(True, which="major", alpha=0.3)
    fig.suptitle(
        rf"$\sigma$ = {float(ds.attrs['flow.sigma']):g}, "
        rf"$\bar\mu$ = {float(ds.attrs['fig3.mubar']):.3g}, "
        f"N = {int(ds.attrs['filament.n_beads'])}",
        fontsize=11,
    )
    fig.tight_layout()
    return fig


def fig3_summary(ds, ndf=None) -> dict:
    """The numbers of the page, from the study dataset (and the ndf measures, if given)."""
    a = ds.attrs
    transient = int(a["fig3.param.transient"])
    n = ds["period_end"].values
    kl = ds["kappa_L_max"].values
    settled = _first_settled(kl, STRAIGHT_KAPPA_L)
    late = slice(settled if settled is not None else n.size, None)
    searched = n >= transient
    d_state = ds["distance_orbit_state"].values
    d_kappa = ds["distance_orbit_curvature"].values
    d_flat = ds["distance_straight_state"].values
    run_1pc, start_1pc = _longest_run((d_state < 1e-2) & searched)

    def q(values, pcts):
        values = np.asarray(values)[late]
        return (
            [float(v) for v in np.nanpercentile(values, pcts)]
            if values.size
            else [np.nan] * len(pcts)
        )

    out = {
        "transient": transient,
        "n_periods": int(n.size - 1),
        "settled": settled,
        "early_kappa_L_median": float(np.median(kl[: settled if settled else n.size])),
        "late_kappa_L": q(kl, [50, 100]),
        "late_orientation": q(ds["orientation"].values, [1, 50, 99]),
        "late_distance_orbit_state": q(d_state, [0, 50, 100]),
        "late_distance_orbit_curvature": q(d_kappa, [0, 10, 50, 90, 100]),
        "late_distance_straightened": q(d_flat, [0, 50, 100]),
        "within_1pc": int(np.sum((d_state < 1e-2) & searched)),
        "searched": int(searched.sum()),
        "run_1pc": run_1pc,
        "start_1pc": start_1pc,
        "returns_curvature": ds["closest_return_curvature"].values,
        "returns_state": ds["closest_return_state"].values,
        "lyapunov": [
            {
                k: ds[f"lyapunov_{k}"].values[i].item()
                for k in ("start", "periods", "eps", "exponent", "stderr", "wall_time_s")
            }
            for i in range(ds.sizes["lyapunov"])
        ],  # fmt: skip
        "orbit_multipliers": _fmt_mult(
            ds["orbit_floquet_real"].values, ds["orbit_floquet_imag"].values
        ),  # fmt: skip
        "straight_multipliers": _fmt_mult(
            ds["straight_floquet_real"].values, ds["straight_floquet_imag"].values
        ),  # fmt: skip
        "orbit_leading": float(
            np.hypot(ds["orbit_floquet_real"].values[0], ds["orbit_floquet_imag"].values[0])
        ),  # fmt: skip
        "straight_leading": float(
            np.hypot(ds["straight_floquet_real"].values[0], ds["straight_floquet_imag"].values[0])
        ),  # fmt: skip
        "coords_median": np.median(ds["floquet_coordinate"].values[late], axis=0)
        if settled is not None
        else None,
        "coords_std": np.std(ds["floquet_coordinate"].values[late], axis=0)
        if settled is not None
        else None,
        "left_out_median": q(ds["floquet_left_out"].values, [50])[0],
    }
    if "tangent_log_growth" in ds:
        logs = ds["tangent_log_growth"].values
        periods = ds["tangent_period"].values
        blocks = np.array_split(np.arange(logs.size), 10)
        means = np.array([logs[b].mean() for b in blocks])
        falls, stretches, rate = orientation_cycles(ds["orientation"].values, settled or 0)
        with_fall = np.array([any(periods[b[0]] - 50 <= f <= periods[b[-1]] for f in falls)
                              for b in blocks])  # fmt: skip
        out["tangent"] = {
            "start": int(periods[0]),
            "periods": int(logs.size),
            "mean": float(logs.mean()),
            "stderr": float(means.std(ddof=1) / np.sqrt(means.size)),
            "block_means": means,
            "quiet_blocks": means[~with_fall],
            "fall_blocks": means[with_fall],
            "rtol": float(str(a["fig3.param.tangent_lyapunov"]).split(",")[2]),
        }  # fmt: skip
        out["cycles"] = {"falls": falls, "stretches": stretches, "rate": rate}
    if "within_kappa_L_max" in ds:
        kl_in = ds["within_kappa_L_max"].values
        phase = ds["within_phase"].values
        out["within"] = [
            {"case": str(c), "start": float(kl_in[k, 0]), "max": float(kl_in[k].max()),
             "at": float(phase[int(np.argmax(kl_in[k]))]), "half": float(kl_in[k, phase.size // 2])}
            for k, c in enumerate(ds["within_case"].values)
        ]  # fmt: skip
    out["here"] = (
        {
            "success": int(a["fig3.here_success"]),
            "residual": float(a["fig3.here_residual"]),
            "message": str(a["fig3.here_message"]),
            "kappa_L_max": float(a["fig3.here_kappa_L_max"]),
            "orientation": float(a["fig3.here_orientation"]),
            "to_orbit_state": float(a["fig3.here_to_orbit_state"]),
            "to_orbit_curvature": float(a["fig3.here_to_orbit_curvature"]),
            "multipliers": _fmt_mult(
                ds["here_floquet_real"].values, ds["here_floquet_imag"].values
            ),
            "late_curvature": q(ds["distance_here_curvature"].values, [10, 50, 90]),
        }
        if "fig3.here_success" in a
        else None
    )
    if ndf is not None:
        m, scene = ndf
        s2 = _first_settled(m["kappa_L_max"], STRAIGHT_KAPPA_L)
        out["ndf"] = {
            "rtol": float(scene.integrator.rtol),
            "settled": s2,
            "kappa_L_median": float(np.median(m["kappa_L_max"][s2:])) if s2 is not None else np.nan,
            "orientation_median": float(np.median(m["orientation"][s2:]))
            if s2 is not None else np.nan,
        }  # fmt: skip
    return out


def _verdict(v, a) -> list[str]:
    """The account the numbers support, in words; each claim tied to its measurement."""
    out = []
    if v["settled"] is None:
        return ["The trajectory does not settle near the straight filament; the account below "
                "does not apply."]  # fmt: skip
    early = [x for x in v["lyapunov"] if x["start"] < v["settled"]]
    late = [x for x in v["lyapunov"] if x["start"] >= v["settled"]]
    within = [w for w in v.get("within", []) if w["case"] != "orbit"]
    out.append(
        f"**A buckled, chaotic stretch, then nearly straight period ends.** For about "
        f"{v['settled']} periods the filament is buckled at its period ends (largest |kappa| L "
        f"median {v['early_kappa_L_median']:.3g}) and chaotic (leading exponent "
        + ", ".join(f"{x['exponent']:.3g} +- {x['stderr']:.2g}" for x in early)
        + " per period from two trajectories), while its orientation drifts. From period end "
        f"{v['settled']} to the end ({v['n_periods'] - v['settled']} periods) it is nearly "
        f"straight at every period end (largest |kappa| L median {v['late_kappa_L'][0]:.3g}, "
        f"at most {v['late_kappa_L'][1]:.3g}) at an orientation of "
        f"{v['late_orientation'][0]:.1f} to {v['late_orientation'][2]:.1f} deg (1-99 %)."
        + (
            " Inside each period it buckles and straightens again: from period ends "
            + ", ".join(w["case"].replace("period end ", "") for w in within)
            + " its largest |kappa| L reaches "
            + ", ".join(f"{w['max']:.3g}" for w in within)
            + f" (first at t = {within[0]['at']:.2f} T) and is back to "
            + ", ".join(f"{w['half']:.2g}" for w in within)
            + " at T/2."
            if within
            else ""
        )
        + " The straight filament itself is a strongly unstable fixed point there (leading "
        f"multiplier {v['straight_leading']:.3g})."
    )
    cyc = v.get("cycles")
    if cyc and len(cyc["falls"]):
        out.append(
            f"**Slow stretches and fast falls.** The late orientation rises slowly, at "
            f"{cyc['rate'] * 100:.2g} deg per 100 periods (median over the stretches), for "
            f"{int(cyc['stretches'].min())} to {int(cyc['stretches'].max())} periods, and then "
            f"falls by more than 0.8 deg within 50 periods; {len(cyc['falls'])} falls (at period "
            f"ends {', '.join(str(f) for f in cyc['falls'])}) in {v['n_periods'] - v['settled']} "
            "periods: an intermittent cycle (figure: the orientation, upper left; the period ends "
            "in the plane of the saddle's two leading Floquet directions, lower middle)."
        )
    tan = v.get("tangent")
    if tan:
        out.append(
            f"**Lyapunov exponent.** Along the stored trajectory, the tangent map "
            f"(rtol {tan['rtol']:g}, linearised at each period end) grows by "
            f"{tan['mean']:.3g} +- {tan['stderr']:.2g} per period on average over periods "
            f"{tan['start']} to {tan['start'] + tan['periods'] - 1} (10 blocks); the blocks "
            "without a fall give "
            + ", ".join(f"{m:.2g}" for m in tan["quiet_blocks"])
            + ", those with one "
            + ", ".join(f"{m:.2g}" for m in tan["fall_blocks"])
            + f". Without the falls the mean is {tan['quiet_blocks'].mean():.2g} per period "
            f"({int(np.sum(tan['quiet_blocks'] < 0))} of {tan['quiet_blocks'].size} blocks "
            "negative), against ln of the saddle's unstable multiplier, "
            f"ln {v['orbit_leading']:.4g} = {np.log(v['orbit_leading']):.3g}. The "
            "two-trajectory estimates depend on the perturbation ("
            + ", ".join(f"{x['exponent']:.3g} +- {x['stderr']:.2g} with eps {x['eps']:g} over "
                        f"{x['periods']} periods from {x['start']}" for x in late)
            + "): they measure finite-size growth, not the linear exponent."
        )  # fmt: skip
    far = v["late_distance_orbit_curvature"][2] > 0.1
    out.append(
        f"**The period-1 orbit of the earlier account** (solved at mubar "
        f"{float(a['fig3.param.orbit_mubar']):.6g}, where its branch starts) is nearly straight "
        f"at its period end as well (largest |kappa| L {float(a['fig3.orbit_kappa_L_max']):.3g}, "
        f"{float(a['fig3.orbit_orientation']):.1f} deg) and a saddle: leading multiplier "
        f"{v['orbit_leading']:.4g}. In the unknowns z = (turning angles, l/a, psi_0), where the "
        "N - 1 bond lengths l/a of about 1 set |z|, the late period ends are "
        f"{v['late_distance_orbit_state'][1]:.2g} from it (median) and "
        f"{v['late_distance_straightened'][1]:.2g} from the straightened filament; "
        f"{v['run_1pc']} period ends in a row lie within 1 % of it from period end "
        f"{v['start_1pc']}, the '1 % for 4078 consecutive periods' of the earlier account. In "
        "that norm 1 % cannot tell the orbit from the straight filament. In the curvature (the "
        f"paper's norm) the late period ends are {v['late_distance_orbit_curvature'][2]:.2g} "
        f"from it (median; 10-90 %: {v['late_distance_orbit_curvature'][1]:.2g} to "
        f"{v['late_distance_orbit_curvature'][3]:.2g})."
    )
    here = v.get("here")
    if here:
        out.append(
            f"At the run's own mubar {float(a['fig3.mubar']):.4g}, Newton from the same "
            f"closest period-1 return {'converges' if here['success'] else 'stalls'} "
            f"(relative residual {here['residual']:.2g}; {here['message']}), at a point "
            f"{here['to_orbit_curvature']:.2g} from the orbit in the curvature "
            f"({here['to_orbit_state']:.2g} in z) with largest |kappa| L "
            f"{here['kappa_L_max']:.3g}; the multipliers of DP there: {here['multipliers']}. "
            "The map nearly has a fixed point in the slow stretches, but none was converged."
        )
    if far and tan:
        out.append(
            "**This contradicts the earlier account** (a period-1 orbit dying in a fold at "
            "mubar 1.6442e6, whose ghost the trajectory lingers at, within 1 % of the orbit): the "
            "1 % holds only in a norm in which the straight filament is as close; in shape the "
            f"trajectory stays {v['late_distance_orbit_curvature'][1]:.2g} to "
            f"{v['late_distance_orbit_curvature'][3]:.2g} from the orbit (10-90 %); and where it "
            "lingers (the slow stretches) the linearised map along it grows by "
            f"{tan['quiet_blocks'].mean():.2g} per period on average, not by the saddle's "
            f"ln {v['orbit_leading']:.4g} = {np.log(v['orbit_leading']):.3g} (at mubar "
            f"{float(a['fig3.param.orbit_mubar']):.6g}; the orbit does not exist at the run's "
            "mubar, past its fold): along the slow stretches the map is not linearly that "
            "saddle. The trajectory does come back, stretch after stretch, to one region (the "
            "dense cloud in the lower middle panel), but a region where it is weakly "
            "contracting, not the saddle's. What the trajectory "
            "lives on is an intermittent set of nearly straight period-end shapes at one "
            "orientation, buckling twice in every period: slow drifts of the orientation, each "
            "ended by a fast fall, with a linear exponent indistinguishable from 0 over "
            f"{tan['periods']} periods ({tan['mean']:.2g} +- {tan['stderr']:.2g}). Whether the "
            "slow stretches are the ghost of another orbit (the map nearly has a fixed point "
            "there) is not settled here: no orbit was converged at the run's mubar."
        )
    if "ndf" in v and v["ndf"]["settled"] is not None:
        out.append(
            f"Integrated with ndf at rtol {v['ndf']['rtol']:g} from the same start, the "
            f"trajectory reaches the same kind of state after {v['ndf']['settled']} periods "
            f"(largest |kappa| L {v['ndf']['kappa_L_median']:.3g}, orientation "
            f"{v['ndf']['orientation_median']:.1f} deg), by another path."
        )
    return out


def fig3_report(study_path, markdown_path, figure_path, ndf=None) -> str:
    """Write ``docs/orbits-fig3.md`` (``markdown_path``) and its figure from the study file.

    ``ndf``: run files of the same point integrated with ndf (a comma-separated
    string or a list), drawn and summarised for comparison. Returns the page's text.
    """
    from ..io import read_dataset
    from .figures import save_figure

    ds = read_dataset(study_path)
    ndf_paths = ndf.split(",") if isinstance(ndf, str) else ndf
    ndf_data = _ndf_measures(ndf_paths) if ndf_paths else None
    save_figure(fig3_figure(ds, ndf_data), figure_path)
    v = fig3_summary(ds, ndf_data)
    a = ds.attrs
    figure_rel = Path(figure_path).resolve().relative_to(Path(markdown_path).resolve().parent)
    ret_k, ret_s = v["returns_curvature"], v["returns_state"]
    coords = ""
    if v["coords_median"] is not None:
        labels = [str(d) for d in ds["direction"].values]
        coords = "; ".join(
            f"{labels[k]}: {v['coords_median'][k]:.2g} +- {v['coords_std'][k]:.2g}"
            for k in range(min(4, len(labels)))
        )
    lines = [
        "# The fig.-3 point: what the trajectory lives on",
        "",
        "<!-- written by `python -m filsim.report.fig3` from the study file; "
        "change the code, not this page -->",
        "",
        f"sigma = {float(a['flow.sigma']):g}, mubar = {float(a['fig3.mubar']):.4g}, "
        f"N = {int(a['filament.n_beads'])}; {v['n_periods']} periods with the run's integrator "
        f"({a['fig3.integrator']}, the paper config's) from the straight filament with its "
        "mode-1 perturbation; the study's own map at rtol "
        f"{float(a['fig3.param.orbit_rtol']):g} (rodas4 and its tangent).",
        "",
        f"![the fig.-3 trajectory]({figure_rel})",
        "",
        "## Account",
        "",
        *[p + "\n" for p in _verdict(v, a)],
        "## Measurements",
        "",
        f"- Period-1 orbit of the earlier account: solved at mubar "
        f"{float(a['fig3.param.orbit_mubar']):.6g} from the trajectory's closest period-1 return "
        f"(period end {int(a['fig3.orbit_seed_period_end'])}, distance "
        f"{float(a['fig3.orbit_seed_distance']):.2g} in z): {a['fig3.orbit_message']}, "
        f"{int(a['fig3.orbit_iterations'])} iterations, {float(a['fig3.orbit_s']):.0f} s. "
        f"Leading multipliers {v['orbit_multipliers']} ({int(a['fig3.orbit_floquet_products'])} "
        f"tangent products, {float(a['fig3.orbit_floquet_s']):.0f} s).",
        f"- Straight filament at the last period end's orientation, mubar "
        f"{float(a['fig3.mubar']):.4g}: leading multipliers {v['straight_multipliers']} "
        f"({float(a['fig3.straight_floquet_s']):.0f} s); a multiplier 1 of the family over the "
        "orientation does not show among these.",
        f"- In z, {v['within_1pc']} of the {v['searched']} period ends after the first "
        f"{v['transient']} lie within 1 % of the orbit, {v['run_1pc']} in a row from period end "
        f"{v['start_1pc']}. Late period ends (from {v['settled']}): distance to the orbit in z "
        f"{v['late_distance_orbit_state'][0]:.2g} to {v['late_distance_orbit_state'][2]:.2g}, to "
        f"the straightened filament {v['late_distance_straightened'][0]:.2g} to "
        f"{v['late_distance_straightened'][2]:.2g}; in the curvature "
        f"{v['late_distance_orbit_curvature'][0]:.2g} to "
        f"{v['late_distance_orbit_curvature'][4]:.2g}.",
        "- Lyapunov exponents (filsim.dynamics.lyapunov.filament_lyapunov, the run's "
        "integrator, rigid motion removed, 5 blocks for the error): "
        + "; ".join(
            f"from period end {x['start']}, {x['periods']} periods, eps {x['eps']:g}: "
            f"{x['exponent']:.3g} +- {x['stderr']:.2g} per period ({x['wall_time_s']:.0f} s)"
            for x in v["lyapunov"]
        )
        + ".",
        f"- Closest returns after the first {v['transient']} period ends, p = 1..{len(ret_k)}: "
        f"curvature {np.nanmin(ret_k):.2g} to {np.nanmax(ret_k):.2g} (p = 1, 2, 3: "
        f"{ret_k[0]:.2g}, {ret_k[1]:.2g}, {ret_k[2]:.2g}); z {np.nanmin(ret_s):.2g} to "
        f"{np.nanmax(ret_s):.2g}.",
        f"- Late period ends in the orbit's leading Floquet directions (unit eigenvectors of DP at "
        f"the orbit, coordinates by least squares; median +- standard deviation): {coords}; the "
        f"directions leave out {v['left_out_median']:.2f} of |z_n - z*| (median).",
        "",
        "## Commands",
        "",
        "Shared 2-core machine, several jobs at once: the wall times above are long against an "
        "idle core.",
        "",
        "```",
        *_commands(a, ndf_paths),
        "```",
        "",
    ]
    text = "\n".join(lines)
    Path(markdown_path).parent.mkdir(parents=True, exist_ok=True)
    Path(markdown_path).write_text(text)
    return text


def _commands(a, ndf_paths) -> list[str]:
    runs = str(a["fig3.run_files"]).split(",")
    lines = [
        "# SCENE.yaml: the scene section of config/config.yaml (rodas4, rtol 1e-6); NDF.yaml:",
        "# the same with integrator.method ndf",
        "filsim simulate --scene SCENE.yaml --mubar 1.67e6 --sigma 1 --periods 600 -o " + runs[0],
        *[
            f"filsim simulate --scene SCENE.yaml --mubar 1.67e6 --sigma 1 --periods 4400 "
            f"--initial {runs[0]} -o {r}"
            for r in runs[1:]
        ],
    ]
    if ndf_paths:
        lines.append(f"filsim simulate --scene NDF.yaml --mubar 1.67e6 --sigma 1 --periods 600 "
                     f"-o {ndf_paths[0]}")  # fmt: skip
        lines += [
            f"filsim simulate --scene NDF.yaml --mubar 1.67e6 --sigma 1 --periods 4400 "
            f"--initial {ndf_paths[0]} -o {r}"
            for r in ndf_paths[1:]
        ]
    lines += [
        "python -m filsim.studies.fig3 "
        + " ".join(runs)
        + " -o results/fig3/attractor.nc --work results/fig3/work",
        "python -m filsim.report.fig3 results/fig3/attractor.nc --markdown "
        "docs/orbits-fig3.md --figure docs/gallery/fig3_attractor.png"
        + (f" --ndf {','.join(ndf_paths)}" if ndf_paths else ""),
    ]
    return lines


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m filsim.report.fig3",
        description=(
            "docs/orbits-fig3.md and its figure from the fig.-3 study's NetCDF "
            "(python -m filsim.studies.fig3 writes it)."
        ),
    )
    parser.add_argument("study", help="the study's NetCDF")
    parser.add_argument("--markdown", required=True, help="the page to write")
    parser.add_argument("--figure", required=True, help="the figure to write (PNG)")
    parser.add_argument("--ndf", help="the same study of an ndf run, for comparison")
    args = parser.parse_args(argv)
    fig3_report(args.study, args.markdown, args.figure, ndf=args.ndf)


if __name__ == "__main__":
    main()
