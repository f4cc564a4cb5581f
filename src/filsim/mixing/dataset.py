"""The mixing study's statistics and its Dataset (names, dimensions, units, summary attributes).

:func:`mixing_statistics` turns stroboscopic tracer positions into every
statistic of the study (:mod:`filsim.mixing.statistics`,
:mod:`filsim.mixing.tails`); :func:`mixing_dataset` lays them out with the
filament's state (:mod:`filsim.mixing.state`) in one Dataset, the flat
headline numbers also as attributes (``msd.slope``, ``tail.x.power_law.parameter``, ...).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import xarray as xr

from ..scene import Scene
from . import statistics, tails
from .state import WindowState

COMPONENTS = ("x", "y", "z")
KINDS = tails.KINDS
# the paper's claim for each component: a power law in plane, an exponential out of it
PAPER_TAIL = {"x": "power_law", "y": "power_law", "z": "exponential"}

# the tail parameters' dimension: alpha is a number, lambda a rate per length
TAIL_UNITS = "1 (alpha of a power law) or 1/length (lambda of an exponential)"

VARIABLES = {
    # name: (long_name, dimension in the model's units; stored by filsim.io.quantity)
    "time": ("time since the tracers were seeded", "time"),
    "tracer_position": ("tracer position at period ends", "length"),
    "initial_radius": ("radius of the ring on which the tracer was seeded", "length"),
    "filament_position": ("bead position at period ends", "length"),
    "filament_theta": ("Theta of the filament at period ends (tracer window)", "rad"),
    "filament_bending_energy": ("bending energy at period ends (tracer window)", "energy"),
    "filament_max_curvature": ("max |kappa| L at period ends (tracer window)", "1"),
    "filament_end_to_end": ("end-to-end distance / L at period ends (tracer window)", "1"),
    "filament_log_growth": ("log growth of the period map's tangent over cycle j", "1"),
    "spin_up_theta": ("Theta of the filament at period ends of the spin-up", "rad"),
    "spin_up_bending_energy": ("bending energy at period ends of the spin-up", "energy"),
    "spin_up_max_curvature": ("max |kappa| L at period ends of the spin-up", "1"),
    "state_block_start": ("first period end of the state block", "1"),
    "state_block_stop": ("last period end of the state block", "1"),
    "state_block_lyapunov": ("leading Lyapunov exponent of the period map in the block", "1"),
    "state_block_lyapunov_stderr": ("standard error of the block's exponent", "1"),
    "state_block_theta_step": ("mean |Theta_{n+1} - Theta_n| in the block", "rad"),
    "state_block_max_curvature": ("mean max |kappa| L in the block", "1"),
    "state_block_end_to_end": ("mean end-to-end distance / L in the block", "1"),
    "state_block_bending_energy": ("mean bending energy in the block", "energy"),
    "state_block_label": ("chaotic, marginal or regular, from the block's exponent", "1"),
    "displacement": ("net displacement over cycle j, X((j+1)T) - X(jT)", "length"),
    "msd": ("mean square displacement <|rho(q)|^2> over tracers", "length^2"),
    "msd_component": ("mean square displacement per component <rho_c(q)^2>", "length^2"),
    "msd_centred": ("MSD about the mean displacement <|rho - <rho>|^2>(q)", "length^2"),
    "mean_displacement": ("mean net displacement over tracers <rho(q)>", "length"),
    "lag_q": ("geometric mean of the two lags of a local slope", "1"),
    "msd_local_slope": ("local slope d log MSD / d log q", "1"),
    "msd_centred_local_slope": ("local slope of the MSD about the mean drift", "1"),
    "time_block_start": ("first cycle of the time block", "1"),
    "time_block_stop": ("cycle after the last one of the time block", "1"),
    "msd_cell_slope": ("MSD slope over the last decade of one cell", "1"),
    "msd_centred_cell_slope": ("MSD slope about the drift over the last decade of one cell", "1"),
    "block_msd_slope": ("MSD slope of the time block (last decade of the block)", "1"),
    "block_msd_slope_ci_low": ("lower end of its interval (tracer groups)", "1"),
    "block_msd_slope_ci_high": ("upper end of its interval (tracer groups)", "1"),
    "block_msd_centred_slope": ("MSD slope about the drift of the time block", "1"),
    "block_msd_centred_slope_ci_low": ("lower end of its interval (tracer groups)", "1"),
    "block_msd_centred_slope_ci_high": ("upper end of its interval (tracer groups)", "1"),
    "ccdf_abs_displacement": ("|dX_c| at the CCDF's points (thinned)", "length"),
    "ccdf_probability": ("P(|dX_c| >= x) at those points", "1"),
    "tail_parameter": ("power-law exponent alpha or exponential rate lambda (MLE)", TAIL_UNITS),
    "tail_ci_low": ("lower end of the parameter's interval (cells)", TAIL_UNITS),
    "tail_ci_high": ("upper end of the parameter's interval (cells)", TAIL_UNITS),
    "tail_stderr_iid": ("parameter / sqrt(n_tail), for independent samples", TAIL_UNITS),
    "tail_x_min": ("threshold of the tail fit (minimal KS distance)", "length"),
    "tail_n": ("number of samples above x_min", "1"),
    "tail_ks": ("Kolmogorov-Smirnov distance of the fit above x_min", "1"),
    "tail_gof_p": ("bootstrap goodness-of-fit p (independent samples assumed)", "1"),
    "tail_lr_z": ("Vuong z, power law against exponential (> 0 favours the power law)", "1"),
    "tail_lr_p": ("two-sided p of the Vuong z", "1"),
    "tail_block_parameter": ("tail parameter in each time block at the same x_min", TAIL_UNITS),
    "tail_block_ci_low": ("lower end of its interval (tracer groups)", TAIL_UNITS),
    "tail_block_ci_high": ("upper end of its interval (tracer groups)", TAIL_UNITS),
    "tail_block_n": ("samples of the time block above the window's x_min", "1"),
    "tail_scan_n": ("tail size of a candidate threshold", "1"),
    "tail_scan_x_min": ("candidate threshold", "length"),
    "tail_scan_parameter": ("MLE at the candidate threshold", TAIL_UNITS),
    "tail_scan_ks": ("KS distance at the candidate threshold", "1"),
    "tail_power_law_exponent": ("Hill exponent alpha of P(|dX_c| > x) ~ x^-alpha", "1"),
    "tail_power_law_exponent_stderr": ("alpha / sqrt(n_tail), independent samples", "1"),
    "tail_power_law_threshold": ("x_min of the power-law fit", "length"),
    "tail_exponential_rate": ("MLE rate lambda of an exponential tail of |dX_c|", "1/length"),
    "tail_exponential_rate_stderr": ("lambda / sqrt(n_tail), independent samples", "1/length"),
    "tail_exponential_threshold": ("x_min of the exponential fit", "length"),
    "spin_up_position": ("bead position at spin-up period ends", "length"),
    "tangent_direction": ("unit tangent of the Lyapunov estimate at the last period end", "1"),
    "close_encounters": ("tracer-bead pairs closer than d/2 met by this tracer", "1"),
    "wall_time_cycle": ("wall time of the advection over cycle j", "s"),
    "steps_cycle": ("tracer steps of all tracers over cycle j", "1"),
    "rejected_cycle": ("rejected tracer steps over cycle j", "1"),
    "substeps_cycle": ("sub-steps of the sub-stepped tracers over cycle j", "1"),
}


def _or_none(fn, *args, **kwargs):
    try:
        return fn(*args, **kwargs)
    except ValueError:
        return None


def mixing_statistics(
    tracer_positions: np.ndarray,
    *,
    n_groups: int = 8,
    n_blocks: int = 4,
    confidence: float = 0.95,
    tail_k_min: int = 100,
    gof_samples: int = 0,
    seed: int = 0,
) -> dict[str, Any]:
    """Every statistic of the study from tracer positions (P+1, n, 3).

    Returns a dict: ``displacement`` (P, n, 3), ``rho`` (P+1, n, 3), ``msd``,
    ``msd_component``, ``msd_centred``, ``mean_displacement``; ``local`` and
    ``local_centred``: ``(q_mid, slope)``; ``slope``/``slope_centred``: the
    last-decade slope from ``n_blocks x n_groups`` cells
    (:class:`filsim.mixing.statistics.MsdSlope`), ``window_slope``/
    ``window_slope_centred`` the same over the whole window (groups only),
    ``blocks`` (B, 2) and ``block_slope``/``block_slope_centred``: one
    groups-only :class:`MsdSlope` per time block, with ``block_consistency``
    ``(chi2, dof, p)``; ``tails[c][kind]``: a
    :class:`filsim.mixing.tails.TailModel`, ``tail_blocks[c][kind]`` its
    per-block parameters; ``ccdf_x`` (3, m), ``ccdf_p`` (m,). Pieces the data
    are too short for are None.
    """
    x = np.asarray(tracer_positions, dtype=float)
    dx = statistics.cycle_displacements(x)
    rho = statistics.net_displacements(dx)
    rho_c = statistics.about_mean_drift(rho)
    out: dict[str, Any] = {
        "displacement": dx,
        "rho": rho,
        "msd": statistics.mean_square_displacement(rho),
        "msd_component": np.mean(rho * rho, axis=1),
        "msd_centred": statistics.mean_square_displacement(rho_c),
        "mean_displacement": rho.mean(axis=1),
    }
    out["local"] = statistics.local_slope(out["msd"])
    out["local_centred"] = statistics.local_slope(out["msd_centred"])
    n_groups = min(int(n_groups), x.shape[1])
    out["n_groups"] = n_groups
    n_cycles = dx.shape[0]
    fit = statistics.msd_slope_blocks
    for key, centred in (("", False), ("_centred", True)):
        kw = {"centred": centred, "confidence": confidence}
        out[f"slope{key}"] = _or_none(fit, x, n_groups, n_blocks, **kw)
        out[f"window_slope{key}"] = _or_none(fit, x, n_groups, 1, **kw)
    blocks = _or_none(statistics.time_blocks, n_cycles, n_blocks)
    out["blocks"] = blocks
    for key, centred in (("", False), ("_centred", True)):
        per = []
        for start, stop in blocks if blocks is not None else []:
            per.append(_or_none(fit, x[start : stop + 1], n_groups, 1, centred=centred))
        out[f"block_slope{key}"] = per
    est = [b.estimate if b is not None else None for b in out["block_slope"]]
    out["block_consistency"] = statistics.consistency(
        [e.value if e else np.nan for e in est], [e.stderr if e else np.nan for e in est]
    )
    rng = np.random.default_rng(seed)
    out["tails"] = {}
    out["tail_blocks"] = {}
    for c, name in enumerate(COMPONENTS):
        out["tails"][name] = {}
        out["tail_blocks"][name] = {}
        for kind in KINDS:
            model = _or_none(
                tails.fit_tail, kind, dx[..., c], n_groups=n_groups, n_blocks=n_blocks,
                k_min=tail_k_min, confidence=confidence, rng=rng,
                gof_samples=gof_samples if kind == PAPER_TAIL[name] else 0,
            )  # fmt: skip
            out["tails"][name][kind] = model
            out["tail_blocks"][name][kind] = (
                tails.block_parameters(model, confidence) if model is not None else None
            )
    m = 2000
    ccdf = [tails.thinned_ccdf(np.abs(dx[..., c]), m) for c in range(3)]
    out["ccdf_x"] = np.array([c[0] for c in ccdf])
    out["ccdf_p"] = ccdf[0][1]
    return out


def _slope_attrs(prefix: str, fit) -> dict[str, Any]:
    if fit is None:
        return {f"{prefix}": np.nan}
    e = fit.estimate
    return {
        prefix: e.value,
        f"{prefix}_ci_low": e.ci_low,
        f"{prefix}_ci_high": e.ci_high,
        f"{prefix}_stderr": e.stderr,
        f"{prefix}_dof": e.dof,
        f"{prefix}_confidence": e.confidence,
        f"{prefix}_q_min": fit.q_min,
        f"{prefix}_q_max": fit.q_max,
        f"{prefix}_cells": f"{e.n_blocks}x{e.n_groups}",
    }


def _tail_arrays(stats) -> dict[str, tuple]:
    models = stats["tails"]
    n_b = stats["blocks"].shape[0] if stats["blocks"] is not None else 0
    shape = (len(COMPONENTS), len(KINDS))
    fields = {
        "tail_parameter": ("parameter", float),
        "tail_stderr_iid": ("stderr_iid", float),
        "tail_x_min": ("x_min", float),
        "tail_n": ("n_tail", int),
        "tail_ks": ("ks", float),
        "tail_gof_p": ("gof_p", float),
        "tail_lr_z": ("lr_z", float),
        "tail_lr_p": ("lr_p", float),
    }
    out = {}
    for name, (attr, dtype) in fields.items():
        arr = np.full(shape, -1 if dtype is int else np.nan, dtype=dtype)
        for i, c in enumerate(COMPONENTS):
            for j, kind in enumerate(KINDS):
                if models[c][kind] is not None:
                    arr[i, j] = getattr(models[c][kind], attr)
        out[name] = (("xyz", "kind"), arr)
    # the same per kind, one variable each (xyz,)
    for name, kind, field in (
        ("tail_power_law_exponent", "power_law", "tail_parameter"),
        ("tail_power_law_exponent_stderr", "power_law", "tail_stderr_iid"),
        ("tail_power_law_threshold", "power_law", "tail_x_min"),
        ("tail_exponential_rate", "exponential", "tail_parameter"),
        ("tail_exponential_rate_stderr", "exponential", "tail_stderr_iid"),
        ("tail_exponential_threshold", "exponential", "tail_x_min"),
    ):
        out[name] = (("xyz",), out[field][1][:, KINDS.index(kind)].copy())
    for name, k in (("tail_ci_low", 0), ("tail_ci_high", 1)):
        arr = np.full(shape, np.nan)
        for i, c in enumerate(COMPONENTS):
            for j, kind in enumerate(KINDS):
                if models[c][kind] is not None:
                    arr[i, j] = models[c][kind].ci[k]
        out[name] = (("xyz", "kind"), arr)
    for name, key in (
        ("tail_block_parameter", "parameter"),
        ("tail_block_ci_low", "ci_low"),
        ("tail_block_ci_high", "ci_high"),
        ("tail_block_n", "n_tail"),
    ):
        arr = np.full((*shape, n_b), np.nan)
        for i, c in enumerate(COMPONENTS):
            for j, kind in enumerate(KINDS):
                blocks = stats["tail_blocks"][c][kind]
                if blocks is not None and n_b:
                    arr[i, j] = blocks[key]
        out[name] = (("xyz", "kind", "time_block"), arr)
    scans = [m.scan for c in COMPONENTS for m in models[c].values() if m is not None]
    n_cand = scans[0].tail_size.size if scans else 0
    for name, attr in (
        ("tail_scan_n", "tail_size"),
        ("tail_scan_x_min", "threshold"),
        ("tail_scan_parameter", "parameter"),
        ("tail_scan_ks", "ks"),
    ):
        arr = np.full((*shape, n_cand), np.nan)
        for i, c in enumerate(COMPONENTS):
            for j, kind in enumerate(KINDS):
                model = models[c][kind]
                if model is not None:
                    arr[i, j] = getattr(model.scan, attr)
        out[name] = (("xyz", "kind", "candidate"), arr)
    return out


def _tail_attrs(stats) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for c in COMPONENTS:
        for kind in KINDS:
            model = stats["tails"][c][kind]
            key = f"tail.{c}.{kind}"
            if model is None:
                out[f"{key}.parameter"] = np.nan
                continue
            out.update(
                {
                    f"{key}.parameter": model.parameter,
                    f"{key}.ci_low": model.ci[0],
                    f"{key}.ci_high": model.ci[1],
                    f"{key}.stderr_iid": model.stderr_iid,
                    f"{key}.x_min": model.x_min,
                    f"{key}.n_tail": model.n_tail,
                    f"{key}.ks": model.ks,
                    f"{key}.gof_p": model.gof_p,
                    f"{key}.gof_samples": model.gof_samples,
                    f"{key}.lr_z": model.lr_z,
                    f"{key}.lr_p": model.lr_p,
                }
            )
            blocks = stats["tail_blocks"][c][kind]
            _, _, p = statistics.consistency(blocks["parameter"], blocks["stderr"])
            out[f"{key}.subwindow_p"] = p
    return out


def _block_slope_arrays(stats) -> dict[str, tuple]:
    out = {}
    for key, name in (("", "block_msd_slope"), ("_centred", "block_msd_centred_slope")):
        fits = stats[f"block_slope{key}"]
        for suffix, attr in (("", "value"), ("_ci_low", "ci_low"), ("_ci_high", "ci_high")):
            vals = [getattr(f.estimate, attr) if f is not None else np.nan for f in fits]
            out[f"{name}{suffix}"] = (("time_block",), np.array(vals, dtype=float))
    for key, name in (("", "msd_cell_slope"), ("_centred", "msd_centred_cell_slope")):
        fit = stats[f"slope{key}"]
        n_b = stats["blocks"].shape[0] if stats["blocks"] is not None else 0
        cells = fit.cell_slopes if fit is not None else np.full((n_b, stats["n_groups"]), np.nan)
        out[name] = (("time_block", "group"), cells)
    return out


def _state_vars(state: WindowState) -> dict[str, tuple]:
    return {
        "filament_theta": (("strobe",), state.theta),
        "filament_bending_energy": (("strobe",), state.bending_energy),
        "filament_max_curvature": (("strobe",), state.max_curvature),
        "filament_end_to_end": (("strobe",), state.end_to_end),
        "filament_log_growth": (("cycle",), state.log_growth),
        "state_block_start": (("state_block",), state.block_start),
        "state_block_stop": (("state_block",), state.block_stop),
        "state_block_lyapunov": (("state_block",), state.block_lyapunov),
        "state_block_lyapunov_stderr": (("state_block",), state.block_lyapunov_stderr),
        "state_block_theta_step": (("state_block",), state.block_theta_step),
        "state_block_max_curvature": (("state_block",), state.block_max_curvature),
        "state_block_end_to_end": (("state_block",), state.block_end_to_end),
        "state_block_bending_energy": (("state_block",), state.block_bending_energy),
        "state_block_label": (("state_block",), np.array(state.block_label, dtype=str)),
    }


def mixing_dataset(
    scene: Scene,
    spec: Mapping[str, Any],
    *,
    strobe_times: np.ndarray,
    tracer_positions: np.ndarray,
    initial_radius: np.ndarray,
    filament_positions: np.ndarray,
    spin_up_positions: np.ndarray,
    state: WindowState,
    spin_up_state: WindowState,
    close_encounters: np.ndarray,
    per_cycle: Mapping[str, np.ndarray],
    attrs: Mapping[str, Any],
) -> xr.Dataset:
    """The study's Dataset from its arrays (see :data:`VARIABLES` for names and units).

    Dimensions: ``strobe`` (period ends, coordinate ``time``), ``tracer``,
    ``xyz`` (tracer components), ``bead`` and ``component`` (filament),
    ``cycle`` (P cycles), ``q`` (0..P), ``lag`` (local slopes), ``rank``
    (thinned CCDF points), ``time_block`` and ``group`` (the cells),
    ``kind`` (tail models), ``candidate`` (thresholds tried),
    ``state_block`` and ``spin_up_strobe``. ``per_cycle``: ``wall_time_cycle``,
    ``steps_cycle``, ``rejected_cycle``, ``substeps_cycle`` (P,).
    """
    from ..io import file_attrs, netcdf_attrs, provenance, scene_attrs

    stats = mixing_statistics(
        tracer_positions,
        n_groups=int(spec["n_groups"]),
        n_blocks=int(spec["n_blocks"]),
        confidence=float(spec["confidence"]),
        tail_k_min=int(spec["tail_k_min"]),
        gof_samples=int(spec["gof_samples"]),
        seed=int(spec["seed"]),
    )
    n_strobe, n_tr, _ = tracer_positions.shape
    fil = scene.filament
    blocks = stats["blocks"] if stats["blocks"] is not None else np.zeros((0, 2), dtype=int)
    q_mid, local = stats["local"]
    coords = {
        "strobe": ("strobe", np.arange(n_strobe)),
        "time": ("strobe", np.asarray(strobe_times, dtype=float)),
        "tracer": ("tracer", np.arange(n_tr)),
        "xyz": ("xyz", list(COMPONENTS)),
        "kind": ("kind", list(KINDS)),
        "bead": ("bead", np.arange(fil.n_beads)),
        "component": ("component", list(COMPONENTS[: fil.dim])),
        "cycle": ("cycle", np.arange(max(n_strobe - 1, 0))),
        "q": ("q", np.arange(n_strobe)),
        "lag_q": ("lag", q_mid),
        "time_block_start": ("time_block", blocks[:, 0]),
        "time_block_stop": ("time_block", blocks[:, 1]),
        "spin_up_strobe": ("spin_up_strobe", np.arange(spin_up_positions.shape[0])),
    }
    data = {
        "tracer_position": (("strobe", "tracer", "xyz"), tracer_positions),
        "initial_radius": (("tracer",), np.asarray(initial_radius, dtype=float)),
        "filament_position": (("strobe", "bead", "component"), filament_positions),
        "spin_up_theta": (("spin_up_strobe",), spin_up_state.theta),
        "spin_up_bending_energy": (("spin_up_strobe",), spin_up_state.bending_energy),
        "spin_up_max_curvature": (("spin_up_strobe",), spin_up_state.max_curvature),
        "displacement": (("cycle", "tracer", "xyz"), stats["displacement"]),
        "msd": (("q",), stats["msd"]),
        "msd_component": (("q", "xyz"), stats["msd_component"]),
        "msd_centred": (("q",), stats["msd_centred"]),
        "mean_displacement": (("q", "xyz"), stats["mean_displacement"]),
        "msd_local_slope": (("lag",), local),
        "msd_centred_local_slope": (("lag",), stats["local_centred"][1]),
        "ccdf_abs_displacement": (("xyz", "rank"), stats["ccdf_x"]),
        "ccdf_probability": (("rank",), stats["ccdf_p"]),
        "tail_power_law_exponent": ("Hill exponent alpha of P(|dX_c| > x) ~ x^-alpha", "1"),
        "tail_power_law_exponent_stderr": ("alpha / sqrt(n_tail), independent samples", "1"),
        "tail_power_law_threshold": ("x_min of the power-law fit", "length"),
        "tail_exponential_rate": ("MLE rate lambda of an exponential tail of |dX_c|", "1/length"),
        "tail_exponential_rate_stderr": ("lambda / sqrt(n_tail), independent samples", "1/length"),
        "tail_exponential_threshold": ("x_min of the exponential fit", "length"),
        "close_encounters": (("tracer",), np.asarray(close_encounters, dtype=np.int64)),
    }
    for name, values in per_cycle.items():
        data[name] = (("cycle",), np.asarray(values))
    data.update(_state_vars(state))
    data.update(_block_slope_arrays(stats))
    data.update(_tail_arrays(stats))
    ds = xr.Dataset(data_vars=data, coords=coords)
    for name in INDEX_NAMES:
        if name in ds.dims and name not in ds.coords:
            ds = ds.assign_coords({name: np.arange(ds.sizes[name])})
    cf_attributes(ds)

    out = file_attrs(
        "filsim mixing: passive tracers in the flow of a filament (paper III.C)",
        "Passive tracers advected by the flow a filament induces in time-periodic shear "
        "(Rotne-Prager-Yamakawa) plus the shear: tracer and filament positions at the period "
        "ends, the filament's state per block of periods, the mean square displacement with "
        "its local slope and its slope over the last decade of q with intervals from "
        "independent time blocks x tracer groups, and the tails of the per-cycle "
        "displacements fitted with x_min by the KS distance, with intervals and goodness of "
        "fit.",
    )
    out.update(scene_attrs(scene))
    for key, value in spec.items():
        out[f"tracers.{key}"] = value  # None is left out: there is no empty attribute
    out.update(_slope_attrs("msd.slope", stats["slope"]))
    out.update(_slope_attrs("msd_centred.slope", stats["slope_centred"]))
    out.update(_slope_attrs("msd.window_slope", stats["window_slope"]))
    out.update(_slope_attrs("msd_centred.window_slope", stats["window_slope_centred"]))
    chi2, dof, p = stats["block_consistency"]
    out.update({"msd.subwindow_chi2": chi2, "msd.subwindow_dof": dof, "msd.subwindow_p": p})
    out.update(_tail_attrs(stats))
    out["close_encounters_total"] = int(np.sum(close_encounters))
    out["window.verdict"] = state.verdict
    out["window.block_labels"] = ",".join(state.block_label)
    out["window.block_periods"] = int(spec["state_block_periods"])
    out["spin_up.verdict"] = spin_up_state.verdict
    out.update(attrs)
    out.update(provenance())  # who computed the statistics (a run's own is under run.*)
    ds.attrs.update(netcdf_attrs(_no_empty(out)))
    return ds


INDEX_NAMES = {
    "strobe": "period index j since seeding (t = j T)",
    "tracer": "tracer index",
    "bead": "bead index i, 0 at the top end",
    "cycle": "cycle index j (from t = jT to (j+1)T)",
    "q": "number of cycles q",
    "lag": "index of a local slope",
    "rank": "index of a CCDF point",
    "time_block": "time block index",
    "group": "tracer group index (tracer k is in group k mod the number of groups)",
    "candidate": "index of a candidate threshold",
    "state_block": "index of a block of the filament's state",
    "spin_up_strobe": "period index of the spin-up",
}
LABELS = {"xyz": "Cartesian component", "component": "Cartesian component", "kind": "tail model"}


def cf_attributes(ds: xr.Dataset) -> xr.Dataset:
    """CF attributes in place: :data:`VARIABLES` as :func:`filsim.io.quantity` writes them
    (data variables marked modelResult), the index coordinates, the label coordinates."""
    from ..io import index_coordinate, quantity

    for name, (long_name, units) in VARIABLES.items():
        if name in ds.variables:
            ds[name].attrs.update(quantity(long_name, units))
            if name in ds.data_vars:
                ds[name].attrs["coverage_content_type"] = "modelResult"
    for name, long_name in INDEX_NAMES.items():
        if name in ds.coords:
            ds[name].attrs.update(index_coordinate(long_name))
    for name, long_name in LABELS.items():
        if name in ds.coords:
            ds[name].attrs.update(long_name=long_name, units="1")
    return ds


def _no_empty(mapping: Mapping[str, Any]) -> dict[str, Any]:
    """``mapping`` with empty strings as None (left out: NetCDF has no empty attribute)."""
    return {k: (None if isinstance(v, str) and v == "" else v) for k, v in mapping.items()}
