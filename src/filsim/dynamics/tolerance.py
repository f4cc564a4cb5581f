"""Which integrator tolerance the phase runs need: Theta and labels between tol and tol/10.

The same points are run at a ladder of tolerances (rtol = atol). At each
tolerance a point has a label (:func:`filsim.dynamics.robustness.label_of`)
and, when it ends on a periodic orbit, Theta at the orbit's points: the
last ``p`` period ends of the run. The orbit counts as *settled* when those
moved by at most ``settle_fraction * theta_target`` over the last period
(its drift); a run that settled late is still approaching its orbit, and
its Theta measures that approach, not the integrator's error. Between one
tolerance and the next tighter one, the study records whether the label
changed and, where both runs settled on an orbit of the same period, how
far Theta moved (the largest difference over the orbit's points, after the
best cyclic shift); the same against the tightest tolerance.

The tolerance chosen is the loosest one whose step to the next tighter one
moves Theta on every settled orbit by at most a stated target (and has at
least one settled orbit to show it). Labels are not part of the choice: a
label that changes at every step of the ladder does not converge with the
tolerance (a chaotic transient ends at a time that any perturbation
changes), and the table shows whether the number of changed labels falls
as the tolerance tightens.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ..io import complete_cf, file_attrs, grid_point, read_run, write_dataset
from .bifurcation import attractor_period
from .phase_files import PHASE_DEFAULTS
from .phases import PHASES, classify
from .robustness import label_of, markdown_table, write_csv, write_text


def orbit_distance(a: Sequence[float], b: Sequence[float]) -> float:
    """Largest |a_k - b_{k+s}| over an orbit's points, minimised over cyclic shifts ``s``.

    nan when the two orbits have different lengths (periods) or none.
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.size == 0 or a.size != b.size:
        return math.nan
    return float(min(np.max(np.abs(a - np.roll(b, s))) for s in range(a.size)))


def orbit_drift(theta: Sequence[float], period: int) -> float:
    """Largest change of Theta at the orbit's points over its last period,
    ``max_k |theta[-p + k] - theta[-2p + k]|``; nan without an orbit or two periods."""
    theta = np.asarray(theta, dtype=float)
    if period <= 0 or theta.size < 2 * period:
        return math.nan
    return float(np.max(np.abs(theta[-period:] - theta[-2 * period : -period])))


def tolerance_dataset(
    paths: Sequence[str | Path],
    transient: int,
    phases: dict[str, Any] | None = None,
    settle_tol: float = math.inf,
) -> xr.Dataset:
    """Labels and orbit Theta of runs at several tolerances (tolerance, point).

    ``settle_tol`` [rad]: the largest drift (:func:`orbit_drift`) of an orbit
    whose Theta is compared."""
    params = PHASE_DEFAULTS | dict(phases or {})
    entries = []
    for path in paths:
        run = read_run(path)
        mubar, sigma = grid_point(run)
        tol = float(run.attrs["integrator.rtol"])
        verdict = classify(
            run,
            transient=int(transient),
            tol=float(params["tol"]),
            max_period=int(params["max_period"]),
            straight_tol=float(params["straight_tol"]),
        )
        p = attractor_period(verdict.label, verdict.period)
        theta = np.asarray(run["theta"].values)
        orbit = theta[-p:] if p > 0 else np.empty(0)
        wall = float(run.attrs["wall_time_s"]) / max(int(run.sizes["strobe"]) - 1, 1)
        entries.append((tol, (sigma, mubar), verdict, p, orbit, wall, run.attrs, theta))
    tolerances = sorted({e[0] for e in entries}, reverse=True)
    points = sorted({e[1] for e in entries})
    shape = (len(tolerances), len(points))
    max_p = max([e[3] for e in entries] + [1])
    label = np.full(shape, "", dtype=object)
    code = np.full(shape, -1, dtype=np.int8)
    period = np.full(shape, -1, dtype=np.int32)
    orbit = np.full((*shape, max_p), np.nan)
    wall = np.full(shape, np.nan)
    steps = np.full(shape, np.nan)
    drift = np.full(shape, np.nan)
    settle = np.full(shape, -2, dtype=np.int32)
    for tol, point, verdict, p, theta, w, attrs, full in entries:
        i, j = tolerances.index(tol), points.index(point)
        label[i, j] = label_of(verdict.label, verdict.period)
        code[i, j] = PHASES.index(verdict.label)
        period[i, j] = p
        orbit[i, j, : theta.size] = theta
        wall[i, j] = w
        drift[i, j] = orbit_drift(full, p)
        settle[i, j] = verdict.settle_index
        n = float(attrs.get("counter.n_steps", math.nan))
        steps[i, j] = n / max(int(attrs.get("periods_completed", 1)), 1)
    # a straight filament's Theta is 0 at every tolerance: no measure of accuracy
    settled = np.isfinite(drift) & (drift <= settle_tol) & (label != "straight")

    def moved(i, k, j):
        if settled[i, j] and settled[k, j] and period[i, j] == period[k, j]:
            p = int(period[i, j])
            return orbit_distance(orbit[i, j, :p], orbit[k, j, :p])
        return math.nan

    # each tolerance against the next tighter one (the last row has none) and the tightest
    d_theta = np.full(shape, np.nan)
    d_tightest = np.full(shape, np.nan)
    changed = np.full(shape, -1, dtype=np.int8)
    last = len(tolerances) - 1
    for j in range(len(points)):
        for i in range(last):
            changed[i, j] = int(label[i, j] != label[i + 1, j])
            d_theta[i, j] = moved(i, i + 1, j)
            d_tightest[i, j] = moved(i, last, j)
    dims = ("tolerance", "point")
    ds = xr.Dataset(
        {
            "label": (dims, label.astype(str), {"long_name": "phase label"}),
            "phase_code": (
                dims,
                code,
                {
                    "flag_values": np.arange(len(PHASES), dtype=np.int8),
                    "flag_meanings": " ".join(PHASES),
                },
            ),
            "attractor_period": (dims, period, {"long_name": "period the run ends on"}),
            "orbit_theta": (
                (*dims, "slot"),
                orbit,
                {"units": "rad", "long_name": "Theta at the orbit's last period ends"},
            ),
            "delta_theta_next": (
                dims,
                d_theta,
                {"units": "rad", "long_name": "orbit Theta moved at the next tighter tolerance"},
            ),
            "delta_theta_tightest": (
                dims,
                d_tightest,
                {"units": "rad", "long_name": "orbit Theta against the tightest tolerance"},
            ),
            "orbit_drift": (
                dims,
                drift,
                {"units": "rad", "long_name": "orbit Theta moved over the run's last period"},
            ),
            "settled": (
                dims,
                settled.astype(np.int8),
                {"long_name": "1 if bent and its drift <= settle_tol"},
            ),
            "settle_index": (dims, settle, {"long_name": "strobe index the label holds from"}),
            "label_changed_next": (
                dims,
                changed,
                {"long_name": "1 if the label changes at the next tighter tolerance, -1 none"},
            ),
            "wall_time_per_period": (dims, wall, {"units": "s"}),
            "steps_per_period": (dims, steps, {"units": "1"}),
        },
        coords={
            "tolerance": ("tolerance", tolerances, {"long_name": "rtol = atol"}),
            "point": np.arange(len(points)),
            "sigma": ("point", [p[0] for p in points]),
            "mubar": ("point", [p[1] for p in points]),
        },
    )
    complete_cf(
        ds,
        {
            "point": "index of the point",
            "sigma": "frequency ratio sigma = omega / S",
            "mubar": "mubar",
            "slot": "index of the orbit's point",
            "wall_time_per_period": "wall time per period of the run",
            "steps_per_period": "integrator steps per period",
            "phase_code": "dynamical phase (code)",
        },
    )
    ds.attrs.update(
        file_attrs(
            "filsim integrator tolerance study of the phase runs",
            "Labels and Theta on the orbits runs end on, at a ladder of integrator "
            "tolerances, each compared with the next tighter one and the tightest.",
        )
    )
    ds.attrs["transient"] = int(transient)
    ds.attrs["settle_tol"] = float(settle_tol)
    if entries:
        first = entries[0][6]
        for key in ("integrator.method", "filament.n_beads", "periods_completed"):
            ds.attrs[key] = first[key]
    return ds


def loosest_per_point(ds: xr.Dataset, theta_target: float) -> np.ndarray:
    """Per point, the loosest tolerance whose step to the next moves its settled orbit's
    Theta by at most ``theta_target``; nan where no step compares or none meets it."""
    tolerances = ds["tolerance"].values
    moved = ds["delta_theta_next"].values
    out = np.full(ds.sizes["point"], np.nan)
    for j in range(ds.sizes["point"]):
        ok = np.flatnonzero(np.isfinite(moved[:, j]) & (moved[:, j] <= theta_target))
        if ok.size:
            out[j] = tolerances[ok[0]]
    return out


def choose_tolerance(ds: xr.Dataset, theta_target: float) -> dict[str, Any]:
    """The loosest tolerance whose step to the next tighter one moves Theta on every
    settled orbit by at most ``theta_target`` [rad], with at least one settled orbit
    compared; nan if none qualifies."""
    tolerances = ds["tolerance"].values
    for i in range(len(tolerances) - 1):
        moved = ds["delta_theta_next"].values[i]
        if not np.isfinite(moved).any():
            continue
        worst = float(np.nanmax(moved))
        if worst <= theta_target:
            return {
                "tolerance": float(tolerances[i]),
                "next": float(tolerances[i + 1]),
                "max_delta_theta": worst,
                "theta_target": float(theta_target),
            }
    return {
        "tolerance": math.nan,
        "next": math.nan,
        "max_delta_theta": math.nan,
        "theta_target": float(theta_target),
    }


def tolerance_to_files(
    paths: Sequence[str | Path],
    transient: int,
    theta_target: float,
    *,
    output: str | Path,
    csv_path: str | Path,
    md_path: str | Path,
    phases: dict[str, Any] | None = None,
    settle_fraction: float = 0.1,
) -> xr.Dataset:
    """:func:`tolerance_dataset` with the choice (attrs ``chosen_*``) and its tables; an
    orbit counts as settled when its drift is at most ``settle_fraction * theta_target``."""
    ds = tolerance_dataset(paths, transient, phases, settle_tol=settle_fraction * theta_target)
    chosen = choose_tolerance(ds, theta_target)
    ds.attrs.update({f"chosen_{k}": v for k, v in chosen.items()})
    ds["loosest_tolerance"] = (
        "point",
        loosest_per_point(ds, theta_target),
        {
            "long_name": "loosest tolerance meeting theta_target at this point (nan: none)",
            "units": "1",
            "coverage_content_type": "modelResult",
        },
    )
    write_dataset(ds, output)
    header = [
        "sigma",
        "mubar",
        "tolerance",
        "label",
        "label_at_tol_over_10",
        "label_changed",
        "settle_index",
        "orbit_drift_rad",
        "delta_theta_rad",
        "delta_theta_tightest_rad",
        "steps_per_period",
    ]
    rows = []
    tolerances = ds["tolerance"].values
    for j in range(ds.sizes["point"]):
        for i, tol in enumerate(tolerances):
            last = i == len(tolerances) - 1
            rows.append(
                [
                    float(ds["sigma"].values[j]),
                    float(ds["mubar"].values[j]),
                    float(tol),
                    str(ds["label"].values[i, j]),
                    "" if last else str(ds["label"].values[i + 1, j]),
                    "" if last else ("yes" if ds["label_changed_next"].values[i, j] else "no"),
                    int(ds["settle_index"].values[i, j]),
                    float(ds["orbit_drift"].values[i, j]),
                    float(ds["delta_theta_next"].values[i, j]),
                    float(ds["delta_theta_tightest"].values[i, j]),
                    float(ds["steps_per_period"].values[i, j]),
                ]
            )
    write_csv(csv_path, header, rows)
    per_tol = []
    for i, tol in enumerate(tolerances[:-1]):
        moved = ds["delta_theta_next"].values[i]
        per_tol.append(
            [
                float(tol),
                float(tolerances[i + 1]),
                int((ds["label_changed_next"].values[i] == 1).sum()),
                ds.sizes["point"],
                int(np.isfinite(moved).sum()),
                float(np.nanmax(moved)) if np.isfinite(moved).any() else math.nan,
                float(np.nanmean(ds["steps_per_period"].values[i])),
                float(np.nanmean(ds["wall_time_per_period"].values[i])),
            ]
        )
    text = (
        "# Integrator tolerance of the phase runs\n\n"
        f"{ds.sizes['point']} points, each run {ds.attrs.get('periods_completed')} periods with "
        f"{ds.attrs.get('integrator.method')} (N = {ds.attrs.get('filament.n_beads')}) at "
        "rtol = atol = each tolerance; labels after a transient of "
        f"{ds.attrs['transient']} periods; delta Theta: the largest change of Theta over the "
        "points of the orbit a run ends on, between the tolerance and the next tighter one, "
        "where both runs settled on an orbit of the same period (drift over the last period "
        f"at most {ds.attrs['settle_tol']:g} rad).\n\n"
        + markdown_table(
            [
                "tolerance",
                "next",
                "labels changed",
                "points",
                "settled orbits compared",
                "max delta Theta [rad]",
                "mean steps per period",
                "mean wall time per period [s]",
            ],
            per_tol,
        )
        + (
            f"\nChosen: {chosen['tolerance']:g}, the loosest whose step to {chosen['next']:g} "
            f"moves Theta on the settled orbits by at most {chosen['max_delta_theta']:.3g} rad "
            f"(target {theta_target:g} rad).\n"
            if math.isfinite(chosen["tolerance"])
            else f"\nNo tolerance of the ladder meets the target {theta_target:g} rad.\n"
        )
        + "\nPer point with a settled orbit, the loosest tolerance whose step to the next "
        f"moves its Theta by at most {theta_target:g} rad (blank: none of the ladder):\n\n"
        + markdown_table(
            ["sigma", "mubar", "orbit", "loosest tolerance"],
            [
                [
                    float(ds["sigma"].values[j]),
                    float(ds["mubar"].values[j]),
                    " / ".join(sorted({str(v) for v in ds["label"].values[:, j]})),
                    float(ds["loosest_tolerance"].values[j]),
                ]
                for j in range(ds.sizes["point"])
                if np.isfinite(ds["delta_theta_next"].values[:, j]).any()
            ],
        )
        + "\n"
        + markdown_table(header, rows)
        + f"\nfilsim {ds.attrs.get('filsim_version')}, git {ds.attrs.get('git_revision')}\n"
    )
    write_text(md_path, text)
    return ds
