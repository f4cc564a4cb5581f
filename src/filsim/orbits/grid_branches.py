"""The period-1 orbits of a sigma column followed up through the grid's mubar rows.

Every period-1 orbit that the cycle search converged at the smallest mubar of
a sigma column is followed in mubar by pseudo-arclength
(:func:`~filsim.orbits.arclength.filament_branches`, in ``ln mubar``, so that a
step is a fixed fraction of mubar on the log-spaced grid) up through the
column's rows, or to where it ends (a fold where it turns back, a bifurcation
off it, or its map failing), and the bifurcations on the way are named. The
backend of the workflow's ``branches`` rule.

Two kinds of start are not followed, each with its reason in the output:

* the **straight fixed point**: the straight filament is a fixed point of the
  period map at every orientation, a one-parameter family with a Floquet
  multiplier 1 at every mubar. Its orbit equations have a two-dimensional null
  space (the orientation and mubar), so the bordered system of pseudo-arclength
  is singular there; the family itself is known at every mubar without
  continuation;
* a **duplicate**: an orbit within ``duplicate_tol`` of one already followed
  (two seeds converging to the same orbit, or to its image under the rotation
  by pi, a symmetry of the shear).
"""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..io import (
    attr_value,
    complete_cf,
    read_dataset,
    scene_attrs,
    scene_from_dataset,
    write_dataset,
)
from .arclength import ArclengthSettings, Branch, filament_branches
from .branch_data import branches_dataset
from .maps import ShapeMap

# the straight filament: no turning angle above this [rad] (the criterion of
# filsim.report.table2_entries.classify_table2, which counts the straight fixed point apart)
STRAIGHT_ANGLE = 1e-6

# Settings of branches_to_file (the workflow's `cycles.branches`; the schema states
# the same defaults)
BRANCH_DEFAULTS: dict[str, Any] = {
    "rtol": 1.0e-10,
    "tol": 1.0e-9,
    "max_iter": 20,
    "step": 0.02,
    "min_step": 1.0e-4,
    "max_step": 0.1,
    "max_turn": 0.3,
    "locate_tol": 1.0e-4,
    "max_points": 300,
    "max_time_s": None,
    "steps_per_period": 1,
    "n_shoot": 1,
    "switch_doublings": 0,
    "below": 0.5,
    "above": 0.0,
    "duplicate_tol": 1.0e-6,
    "jvp_integrator": None,
    "rms_state": False,
}

FOLLOWED = "followed"
STRAIGHT = "skipped: the straight fixed point"
DUPLICATE = "skipped: duplicate"
NO_START = "no period-1 orbit converged at the first row"


@dataclasses.dataclass
class Start:
    """One period-1 orbit of the first row: where it came from and what became of it.

    cycle: its index in the cycle file (-1: none). status: :data:`FOLLOWED`,
    :data:`STRAIGHT`, :data:`DUPLICATE` or :data:`NO_START`. reason: the
    status in words, with the numbers behind it. branches: indices of its
    branches in the output (the followed one first, then any doubled ones).
    """

    cycle: int
    status: str
    reason: str
    residual: float = math.nan
    max_turning_angle: float = math.nan
    multipliers: str = ""
    branches: list[int] = dataclasses.field(default_factory=list)


def _period1_orbits(ds, tol: float) -> list[int]:
    ok = ds["success"].values.astype(bool)
    return [
        int(k)
        for k in np.flatnonzero(ok & (ds["period"].values == 1) & (ds["residual"].values <= tol))
    ]


def _multipliers_text(ds, k) -> str:
    mult = ds["floquet_real"].values[k] + 1j * ds["floquet_imag"].values[k]
    mult = mult[np.isfinite(mult)]
    return " ".join(
        f"{m.real:.6g}" if abs(m.imag) <= 1e-12 * max(abs(m), 1e-300) else f"{m:.6g}" for m in mult
    )


def _distance(fmap: ShapeMap, a, b) -> float:
    """Relative distance of two period-1 points, the rotation by pi identified."""
    scale = max(float(np.linalg.norm(b)), 1e-300)
    shifts = (np.zeros_like(a), *fmap.symmetry_shifts)
    return min(float(np.linalg.norm(fmap.difference(a + s, b))) / scale for s in shifts)


def column_starts(first_row, params: dict[str, Any]) -> tuple[list[Start], list[np.ndarray]]:
    """The starts of a column from its first row's cycle file, and the orbits to follow.

    Returns the :class:`Start` of every converged period-1 orbit (the followed
    ones without branches yet) and the orbit point of each one to follow, in
    the order of the followed starts.
    """
    p = BRANCH_DEFAULTS | dict(params)
    ds = first_row
    rest = float(ds.attrs["derived.rest_length"])
    fmap = ShapeMap(scene_from_dataset(ds), jvp_method="fd")
    starts: list[Start] = []
    followed: list[np.ndarray] = []
    for k in _period1_orbits(ds, float(p["tol"])):
        kappa = ds["curvature"].values[k, 0]
        angle = float(np.max(np.abs(kappa[np.isfinite(kappa)]))) * rest
        z = np.asarray(ds["state"].values[k, 0], dtype=np.float64)
        common = {
            "cycle": k,
            "residual": float(ds["residual"].values[k]),
            "max_turning_angle": angle,
            "multipliers": _multipliers_text(ds, k),
        }
        if angle <= STRAIGHT_ANGLE:
            starts.append(
                Start(
                    status=STRAIGHT,
                    reason=(
                        f"largest turning angle {angle:.2g} rad <= {STRAIGHT_ANGLE:g}: the "
                        "straight filament, a fixed point at every orientation (a multiplier 1 "
                        "at every mubar), for which the arclength system is singular; not followed"
                    ),
                    **common,
                )
            )
            continue
        near = [
            (j, _distance(fmap, z, other))
            for j, other in zip(
                [s.cycle for s in starts if s.status == FOLLOWED], followed, strict=True
            )
        ]
        twin = next(((j, d) for j, d in near if d <= float(p["duplicate_tol"])), None)
        if twin is not None:
            starts.append(
                Start(
                    status=DUPLICATE,
                    reason=f"within {twin[1]:.2g} of cycle {twin[0]} (rotation by pi identified)",
                    **common,
                )
            )
            continue
        starts.append(Start(status=FOLLOWED, reason="", **common))
        followed.append(z)
    if not starts:
        starts.append(Start(cycle=-1, status=NO_START, reason=NO_START))
    return starts, followed


def _settings(p, mubar_first: float, mubar_last: float) -> ArclengthSettings:
    return ArclengthSettings(
        step=float(p["step"]),
        min_step=float(p["min_step"]),
        max_step=float(p["max_step"]),
        max_turn=float(p["max_turn"]),
        tol=float(p["tol"]),
        max_iter=int(p["max_iter"]),
        locate_tol=float(p["locate_tol"]),
        max_points=int(p["max_points"]),
        max_time_s=math.inf if p["max_time_s"] is None else float(p["max_time_s"]),
        bounds=(mubar_first * (1.0 - float(p["below"])), mubar_last * (1.0 + float(p["above"]))),
        rms_state=bool(p["rms_state"]),
    )


def follow_column(cycle_files, params: dict[str, Any], progress=None):
    """Follow every period-1 orbit of a column's first row; returns (starts, branches, info).

    ``cycle_files``: the column's cycle files (any order; the smallest mubar
    is the first row, the largest the last). ``params``: :data:`BRANCH_DEFAULTS`
    (``below``/``above``: how far below the first row, after a fold, and
    above the last row a branch may go, as fractions). The branches'
    parameters are ``ln(mubar / mubar_first)``.
    """
    unknown = sorted(set(params) - set(BRANCH_DEFAULTS))
    if unknown:
        raise ValueError(f"unknown branch settings {unknown}; allowed: {sorted(BRANCH_DEFAULTS)}")
    p = BRANCH_DEFAULTS | dict(params)
    say = progress or (lambda line: None)
    rows = sorted((read_dataset(f) for f in cycle_files), key=lambda d: d.attrs["derived.mubar"])
    if not rows:
        raise ValueError("no cycle files")
    sigmas = {float(d.attrs["flow.sigma"]) for d in rows}
    if len(sigmas) != 1:
        raise ValueError(f"the cycle files are not one sigma column: sigma {sorted(sigmas)}")
    mubars = [float(d.attrs["derived.mubar"]) for d in rows]
    first = rows[0]
    starts, orbits = column_starts(first, p)
    scene = scene_from_dataset(first)
    settings = _settings(p, mubars[0], mubars[-1])
    branches: list[Branch] = []
    for start in starts:
        if start.status != FOLLOWED:
            say(f"cycle {start.cycle}: {start.status} ({start.reason})")
    for start, z in zip([s for s in starts if s.status == FOLLOWED], orbits, strict=True):
        say(f"cycle {start.cycle}: following from mubar {mubars[0]:.6g} (multipliers "
            f"{start.multipliers})")  # fmt: skip
        got = filament_branches(
            scene,
            z,
            1,
            mubars[0],
            rtol=float(p["rtol"]),
            steps_per_period=int(p["steps_per_period"]),
            n_shoot=int(p["n_shoot"]),
            settings=settings,
            switch_doublings=int(p["switch_doublings"]),
            log_mubar=True,
            jvp_integrator=p["jvp_integrator"],
            progress=say,
        )
        start.branches = list(range(len(branches), len(branches) + len(got)))
        branches.extend(got)
        for b in got:
            say(f"  branch of period {b.period} ({b.origin}): {len(b.points)} points, "
                f"{len(b.bifurcations)} bifurcations; {b.message}")  # fmt: skip
    info = {"mubars": mubars, "sigma": sigmas.pop(), "scene": scene, "settings": settings}
    return starts, branches, info


def _reached_rows(branch: Branch, mubars, mubar_first: float) -> int:
    """Grid rows from the first up to the largest mubar the branch reached."""
    if not branch.points:
        return 0
    top = max(mubar_first * math.exp(pt.parameter) for pt in branch.points)
    return int(sum(m <= top * (1.0 + 1e-12) for m in mubars))


def branches_to_file(cycle_files, params: dict[str, Any], output: str | Path, progress=None):
    """Follow a column's period-1 orbits (:func:`follow_column`) and write the branches
    (:func:`grid_branches_dataset`); returns the dataset."""
    wall = time.perf_counter()
    starts, branches, info = follow_column(cycle_files, params, progress)
    p = BRANCH_DEFAULTS | dict(params)
    attrs = scene_attrs(info["scene"].replace({"filament.mubar": info["mubars"][0]}))
    attrs.update({f"branches.param.{k}": attr_value(v) for k, v in p.items()})
    attrs["cycle_files"] = ",".join(str(f) for f in cycle_files)
    attrs["branches.wall_time_s"] = time.perf_counter() - wall
    ds = grid_branches_dataset(starts, branches, info["mubars"], info["sigma"], attrs,
                               settings=info["settings"])  # fmt: skip
    write_dataset(ds, output)
    return ds


def grid_branches_dataset(starts, branches, mubars, sigma, attrs=None, settings=None):
    """The branches of a column as a dataset.

    :func:`~filsim.orbits.branch_data.branches_dataset` in ``log_mubar_ratio =
    ln(mubar / mubars[0])``, with ``mubar`` per point and the bifurcations'
    ``bifurcation_mubar``/``_mubar_low``/``_mubar_high``, ``branch_start`` (the
    start of each branch), ``branch_rows_reached`` (grid rows from the first up
    to the largest mubar it reached) and, per start (dimension ``start``),
    ``start_cycle``, ``start_status``, ``start_reason``, ``start_residual``,
    ``start_max_turning_angle``, ``start_multipliers``.
    """
    first = float(mubars[0])
    out = dict(attrs or {})
    out.update(
        {
            "branches.sigma": float(sigma),
            "branches.mubar_first": first,
            "branches.grid_mubar": ",".join(f"{m:.6g}" for m in mubars),
            "branches.parameter": "log_mubar_ratio = ln(mubar / branches.mubar_first)",
        }
    )
    ds = branches_dataset(branches, "log_mubar_ratio", out, settings=settings)
    ds["mubar"] = ("point", first * np.exp(ds["log_mubar_ratio"].values))
    ds["mubar"].attrs["long_name"] = "mubar of the point"
    for name, var in (
        ("bifurcation_mubar", "bifurcation_parameter"),
        ("bifurcation_mubar_low", "bifurcation_low"),
        ("bifurcation_mubar_high", "bifurcation_high"),
    ):
        ds[name] = ("bifurcation", first * np.exp(ds[var].values))
        ds[name].attrs["long_name"] = f"{var.replace('_', ' ')} as mubar"
    owner = np.full(len(branches), -1, dtype=np.int32)
    for s, start in enumerate(starts):
        owner[start.branches] = s
    ds["branch_start"] = ("branch", owner)
    ds["branch_start"].attrs["long_name"] = "start (orbit of the first row) of the branch"
    ds["branch_rows_reached"] = (
        "branch",
        np.array([_reached_rows(b, mubars, first) for b in branches], dtype=np.int32),
    )
    ds["branch_rows_reached"].attrs["long_name"] = (
        "grid rows from the first up to the largest mubar the branch reached"
    )
    columns = {
        "start_cycle": (np.int32, "cycle index in the first row's cycle file (-1: none)"),
        "start_status": (str, "followed, or why not"),
        "start_reason": (str, "the status with its numbers"),
        "start_residual": (np.float64, "relative residual of the converged orbit"),
        "start_max_turning_angle": (np.float64, "largest |turning angle| of the orbit [rad]"),
        "start_multipliers": (str, "its Floquet multipliers from the cycle search"),
    }
    fields = ("cycle", "status", "reason", "residual", "max_turning_angle", "multipliers")
    for (name, (dtype, text)), field in zip(columns.items(), fields, strict=True):
        ds[name] = ("start", np.array([getattr(s, field) for s in starts], dtype=dtype))
        ds[name].attrs["long_name"] = text
    ds = ds.assign_coords(start=np.arange(len(starts)))
    for name in ("mubar", "bifurcation_mubar", "bifurcation_mubar_low", "bifurcation_mubar_high"):
        ds[name].attrs["units"] = "1"
    ds.attrs["title"] = "filsim branches of the period-1 orbits of a sigma column"
    ds.attrs["summary"] = (
        "Every period-1 orbit converged at the smallest mubar of a sigma column, followed up "
        "the column by pseudo-arclength in ln mubar, with its stability, the bifurcations on "
        "it and the starts that were not followed (the straight fixed point, duplicates)."
    )
    return complete_cf(ds, {"start": "start index (a period-1 orbit of the first row)"})
