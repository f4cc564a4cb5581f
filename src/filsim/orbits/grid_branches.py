"""The period-1 orbits of a sigma column followed through the grid's mubar rows.

Every period-1 orbit that the cycle search converged in a sigma column is
followed in mubar by pseudo-arclength
(:func:`~filsim.orbits.filament_branches.filament_branches`, in ``ln mubar``, so that a
step is a fixed fraction of mubar on the log-spaced grid), and the
bifurcations on the way are named. The backend of the workflow's ``branches``
rule.

The rows are taken from the smallest mubar up. The orbits of the lowest row
with one to follow are followed up through the column's rows, or to where they
end (a fold where they turn back, a bifurcation off them, or their map
failing). An orbit of a later row that no branch followed so far passes
starts a branch of its own, followed down and up, each direction to
``rows_around`` rows from its start (or through the column, with
``rows_around`` null) or to where it ends. An orbit that an earlier branch
passes is counted as on it (:data:`REACHED`), not started again; where that
branch stopped at the orbit's row as its upper bound, the orbit takes it on up
(:data:`CONTINUED`) to the next bound. So a branch goes up the column row by
row while it lives, each stretch with its own ``max_time_s``, and every
stretch between two rows that holds a followed orbit is covered once.

Whether a branch passes a row's orbit is decided on the branch's own orbit at
that row: every branch is converged at each grid row it passes, the mubar
fixed (its *stations*, :attr:`ArclengthSettings.stations`), and a row's orbit
within ``station_tol`` of a station there (the bound of one orbit across maps,
:data:`~filsim.orbits.search.ACROSS_MAPS_TOL`; distinct period-1 orbits of one
cell were found 1.7 % apart) is on that branch. Where a branch passed a row
without a converged station, its points interpolated at the row's mubar stand
in, within ``reach_tol``.

Two kinds of start are not followed, each with its reason in the output:

* the **straight fixed point**: the straight filament is a fixed point of the
  period map at every orientation, a one-parameter family with a Floquet
  multiplier 1 at every mubar. Its orbit equations have a two-dimensional null
  space (the orientation and mubar), so the bordered system of pseudo-arclength
  is singular there; the family itself is known at every mubar without
  continuation;
* a **duplicate**: an orbit within ``duplicate_tol`` of one already taken at
  its row (two seeds converging to the same orbit, or to its image under the
  rotation by pi, a symmetry of the shear).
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
from .arclength import ArclengthSettings, Branch
from .branch_data import branches_dataset
from .filament_branches import filament_branches
from .maps import ShapeMap
from .search import ACROSS_MAPS_TOL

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
    "map_integrator": None,
    "rms_state": False,
    "rows_around": 1,
    "reach_tol": 5.0e-3,
    "station_tol": ACROSS_MAPS_TOL,
}

FOLLOWED = "followed"
STRAIGHT = "skipped: the straight fixed point"
DUPLICATE = "skipped: duplicate"
REACHED = "on an earlier branch"
CONTINUED = "followed on from an earlier branch"
NO_START = "no period-1 orbit converged in the column"

# how a row's orbit was compared with a branch (Start.distance_from)
STATION = "station"
INTERPOLATED = "interpolated"


@dataclasses.dataclass
class Start:
    """One period-1 orbit of a grid row: where it came from and what became of it.

    cycle: its index in the row's cycle file (-1: none). row: the grid row
    (0: the smallest mubar) and mubar: its mubar. status: :data:`FOLLOWED`,
    :data:`STRAIGHT`, :data:`DUPLICATE`, :data:`REACHED`, :data:`CONTINUED` or
    :data:`NO_START`.
    reason: the status in words, with the numbers behind it. branches: indices
    of its branches in the output (up, then down, each followed by any doubled
    ones). nearest_branch, branch_distance: the branch followed before it that
    passes nearest at its mubar, and that relative distance (-1 and inf: none);
    distance_from: :data:`STATION` (the branch's own orbit converged at this mubar)
    or :data:`INTERPOLATED` (between its points; a branch without a station here).
    """

    cycle: int
    status: str
    reason: str
    residual: float = math.nan
    max_turning_angle: float = math.nan
    multipliers: str = ""
    branches: list[int] = dataclasses.field(default_factory=list)
    row: int = 0
    mubar: float = math.nan
    nearest_branch: int = -1
    branch_distance: float = math.inf
    distance_from: str = ""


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


def row_starts(row_ds, params: dict[str, Any], row: int = 0) -> tuple[list[Start], list]:
    """The starts of one grid row from its cycle file, and the orbits to follow.

    Returns the :class:`Start` of every converged period-1 orbit (the ones to
    follow as :data:`FOLLOWED`, without branches yet) and the orbit point of each
    one to follow, in the order of those starts. A row without one gives no start.
    """
    p = BRANCH_DEFAULTS | dict(params)
    ds = row_ds
    rest = float(ds.attrs["derived.rest_length"])
    mubar = float(ds.attrs["derived.mubar"])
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
            "row": int(row),
            "mubar": mubar,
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
    return starts, followed


def branch_distance(fmap: ShapeMap, branch: Branch, parameter: float, z) -> float:
    """Relative distance of the point ``z`` from ``branch`` at ``parameter``.

    The branch's first orbit points are interpolated linearly in the parameter
    between each pair of consecutive points that bracket it (a branch that turns
    at folds may cross it several times: the nearest crossing counts); ``inf``
    where the branch does not reach ``parameter``.
    """
    best = math.inf
    pts = branch.points
    if len(pts) == 1 and pts[0].parameter == parameter:
        return _distance(fmap, z, pts[0].orbit[0])
    for a, b in zip(pts, pts[1:], strict=False):
        lo, hi = sorted((a.parameter, b.parameter))
        if not lo <= parameter <= hi:
            continue
        t = 0.0 if hi == lo else (parameter - a.parameter) / (b.parameter - a.parameter)
        best = min(best, _distance(fmap, z, (1.0 - t) * a.orbit[0] + t * b.orbit[0]))
    return best


def station_distance(fmap: ShapeMap, branch: Branch, parameter: float, z) -> float:
    """Relative distance of ``z`` from the nearest of ``branch``'s orbits converged at
    ``parameter`` (its stations there, and its start if it started there), ``inf``
    without one."""
    near = [
        _distance(fmap, z, st.orbit[0])
        for st in [*branch.stations, *branch.points[:1]]
        if abs(st.parameter - parameter) <= 1e-9 * max(1.0, abs(parameter))
    ]
    return min(near, default=math.inf)


def _compared(fmap, branch: Branch, parameter: float, z, p) -> tuple[float, str, bool]:
    """``(distance, how, on)``: a row's orbit against a branch, by the branch's station at
    the row when it has one (within ``station_tol``: the same orbit), else by
    interpolation between its points (within ``reach_tol``)."""
    d = station_distance(fmap, branch, parameter, z)
    if math.isfinite(d):
        return d, STATION, d <= float(p["station_tol"])
    d = branch_distance(fmap, branch, parameter, z)
    return d, INTERPOLATED, d <= float(p["reach_tol"])


def _settings(p, low: float, high: float, stations=()) -> ArclengthSettings:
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
        bounds=(low, high),
        rms_state=bool(p["rms_state"]),
        stations=tuple(float(v) for v in stations),
    )


def row_bounds(p, mubars, row: int, lead: bool = False) -> tuple[float, float]:
    """The mubar range a branch started at grid row ``row`` may cover.

    The column: ``below`` (a fraction) under its first row and ``above`` over its
    last. From a row: ``rows_around`` rows down and up from it (null: the whole
    column). A ``lead`` start (an orbit of the lowest row with one to follow)
    goes up through the column. A branch ends at its first point outside, so it
    passes the bounding rows' mubar.
    """
    n = len(mubars)
    low, high = mubars[0] * (1.0 - float(p["below"])), mubars[-1] * (1.0 + float(p["above"]))
    if p["rows_around"] is None:
        return low, high
    k = int(p["rows_around"])
    if k < 1:
        raise ValueError(f"`rows_around` must be at least 1 or null, got {k}")
    lo_row, hi_row = max(row - k, 0), min(row + k, n - 1)
    return (
        low if lo_row == 0 else mubars[lo_row],
        high if lead or hi_row == n - 1 else mubars[hi_row],
    )


def _filament_follower(p, progress):
    """``follow(scene, z, mubar_from, mubar_first, direction, settings)`` by
    :func:`~filsim.orbits.filament_branches.filament_branches`, in ``ln(mubar / mubar_first)``."""

    def follow(scene, z, mubar_from, mubar_first, direction, settings):
        return filament_branches(
            scene,
            z,
            1,
            mubar_from,
            direction=direction,
            rtol=float(p["rtol"]),
            steps_per_period=int(p["steps_per_period"]),
            n_shoot=int(p["n_shoot"]),
            settings=settings,
            switch_doublings=int(p["switch_doublings"]),
            log_mubar=True,
            log_reference=mubar_first,
            jvp_integrator=p["jvp_integrator"],
            map_integrator=p["map_integrator"],
            progress=progress,
        )

    return follow


def follow_column(cycle_files, params: dict[str, Any], progress=None, follow=None):
    """Follow the period-1 orbits of a column's rows; returns (starts, branches, info).

    ``cycle_files``: the column's cycle files (any order; the smallest mubar
    is the first row, the largest the last). ``params``: :data:`BRANCH_DEFAULTS`
    (``below``/``above``: how far below the first row, after a fold, and
    above the last row a branch may go, as fractions; ``rows_around`` and
    ``reach_tol``: the module docstring). The branches' parameters are
    ``ln(mubar / mubar_first)``. ``follow``: the follower (default: the
    filament's map, :func:`_filament_follower`; tests give their own).
    """
    unknown = sorted(set(params) - set(BRANCH_DEFAULTS))
    if unknown:
        raise ValueError(f"unknown branch settings {unknown}; allowed: {sorted(BRANCH_DEFAULTS)}")
    p = BRANCH_DEFAULTS | dict(params)
    say = progress or (lambda line: None)
    follow = follow or _filament_follower(p, say)
    rows = sorted((read_dataset(f) for f in cycle_files), key=lambda d: d.attrs["derived.mubar"])
    if not rows:
        raise ValueError("no cycle files")
    sigmas = {float(d.attrs["flow.sigma"]) for d in rows}
    if len(sigmas) != 1:
        raise ValueError(f"the cycle files are not one sigma column: sigma {sorted(sigmas)}")
    mubars = [float(d.attrs["derived.mubar"]) for d in rows]
    first_scene = scene_from_dataset(rows[0])
    fmap = ShapeMap(first_scene, jvp_method="fd")
    reach_tol = float(p["reach_tol"])
    starts: list[Start] = []
    branches: list[Branch] = []
    # branch -> the row's mubar where it left its upper bound (a row bound, not the column's)
    stopped_at: dict[int, float] = {}
    taken: list[tuple[int, float, np.ndarray]] = []  # (start, parameter, orbit point)
    lead_row = None
    for i, ds in enumerate(rows):
        row, orbits = row_starts(ds, p, row=i)
        todo = iter(orbits)
        parameter = math.log(mubars[i] / mubars[0])
        for start in row:
            starts.append(start)
            tag = f"mubar {mubars[i]:.6g}, cycle {start.cycle}"
            if start.status != FOLLOWED:
                say(f"{tag}: {start.status} ({start.reason})")
                continue
            z = next(todo)
            taken.append((len(starts) - 1, parameter, z))
            near = [
                (j, *_compared(fmap, b, parameter, z, p))
                for j, b in enumerate(branches)
                if b.period == 1
            ]
            # a branch that holds the orbit first, else the nearest
            j, d, how, on = min(
                near, key=lambda c: (not c[3], c[2]), default=(-1, math.inf, "", False)
            )
            start.nearest_branch, start.branch_distance, start.distance_from = j, d, how
            directions = (1.0,) if i == 0 else (1.0, -1.0)
            if on:
                reason = (
                    f"within {d:.2g} of branch {j}'s own orbit converged at this mubar "
                    f"(station_tol {float(p['station_tol']):g})"
                    if how == STATION
                    else f"within {d:.2g} of branch {j} at this mubar (interpolated between "
                    f"its points; reach_tol {reach_tol:g})"
                )
                if stopped_at.get(j) != mubars[i]:
                    start.status, start.reason = REACHED, reason
                    say(f"{tag}: {start.reason}")
                    continue
                # the branch stopped at this row's bound: the orbit takes it on up
                start.status = CONTINUED
                start.reason = f"{reason}, which stopped at this row's bound: followed on up"
                directions = (1.0,)
            lead_row = i if lead_row is None else lead_row
            low, high = row_bounds(p, mubars, i, lead=i == lead_row)
            scene = scene_from_dataset(ds)
            for direction in directions:
                way = "up" if direction > 0 else "down"
                say(f"{tag}: following {way} within mubar {low:.6g}-{high:.6g} "
                    f"(multipliers {start.multipliers})")  # fmt: skip
                settings = _settings(p, low, high, stations=mubars)
                got = follow(scene, z, mubars[i], mubars[0], direction, settings)
                for b in got:
                    if b.origin == "start":
                        b.origin = f"mubar {mubars[i]:.6g}, {way}"
                    say(f"  branch of period {b.period} ({b.origin}): {len(b.points)} points, "
                        f"{len(b.bifurcations)} bifurcations; {b.message}")  # fmt: skip
                # a row's own bound (not the column's top): the orbit there may take it on
                top = high if high in mubars[:-1] else None
                main = got[0] if got else None
                if (
                    top is not None
                    and main is not None
                    and main.points
                    and (
                        main.message.startswith("left the bounds")
                        and main.points[-1].parameter > math.log(high / mubars[0])
                    )
                ):
                    stopped_at[len(branches)] = top
                start.branches.extend(range(len(branches), len(branches) + len(got)))
                branches.extend(got)
    if not starts:
        starts.append(Start(cycle=-1, status=NO_START, reason=NO_START, row=-1))
    # afterwards, against every branch: which of the grid's orbits each one passes
    # (a branch followed later can pass an orbit that an earlier one took)
    grid_orbits = [
        [
            (k, c[0])
            for k, at, z in taken
            if b.period == 1 and (c := _compared(fmap, b, at, z, p))[2]
        ]
        for b in branches
    ]
    info = {
        "mubars": mubars,
        "sigma": sigmas.pop(),
        "scene": first_scene,
        "settings": _settings(p, *row_bounds(p, mubars, 0, lead=True), stations=mubars),
        "grid_orbits": grid_orbits,
    }
    return starts, branches, info


def _rows_spanned(branch: Branch, mubars, mubar_first: float) -> int:
    """Grid rows whose mubar lies within the range the branch covered."""
    if not branch.points:
        return 0
    covered = [mubar_first * math.exp(pt.parameter) for pt in branch.points]
    low, high = min(covered) * (1.0 - 1e-12), max(covered) * (1.0 + 1e-12)
    return int(sum(low <= m <= high for m in mubars))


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
    ds = grid_branches_dataset(
        starts, branches, info["mubars"], info["sigma"], attrs,
        settings=info["settings"], grid_orbits=info["grid_orbits"],
    )  # fmt: skip
    write_dataset(ds, output)
    return ds


def grid_branches_dataset(
    starts, branches, mubars, sigma, attrs=None, settings=None, grid_orbits=None
):
    """The branches of a column as a dataset.

    :func:`~filsim.orbits.branch_data.branches_dataset` in ``log_mubar_ratio =
    ln(mubar / mubars[0])``, with ``mubar`` per point and the bifurcations'
    ``bifurcation_mubar``/``_mubar_low``/``_mubar_high``, ``branch_start`` (the
    start of each branch), ``branch_rows`` (grid rows within its mubar range),
    ``branch_grid_orbits`` (the followed grid orbits it passes, from
    ``grid_orbits``: per branch ``(start, distance)`` pairs, as
    ``"mubar/cycle (distance)"`` text), ``station_mubar`` and ``station_row`` per
    station (a branch's orbit converged at a grid row it passed) and, per start
    (dimension ``start``: a grid
    row's period-1 orbit),
    ``start_cycle``, ``start_row``, ``start_mubar``, ``start_nearest_branch``,
    ``start_branch_distance`` (NaN: no branch before it), ``start_distance_from``,
    ``start_status``,
    ``start_reason``, ``start_residual``, ``start_max_turning_angle``,
    ``start_multipliers``.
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
    station_mubar = first * np.exp(ds["station_log_mubar_ratio"].values)
    ds["station_mubar"] = ("station", station_mubar)
    ds["station_mubar"].attrs["long_name"] = "mubar of the station (a grid row)"
    rows = np.asarray(mubars, dtype=np.float64)
    at_row = [np.flatnonzero(np.abs(np.log(rows / m)) <= 1e-9) for m in station_mubar]
    ds["station_row"] = ("station", np.array([k[0] if k.size else -1 for k in at_row], np.int32))
    ds["station_row"].attrs["long_name"] = (
        "grid row of the station (0: the smallest mubar; -1: none)"
    )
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
    ds["branch_start"].attrs["long_name"] = "start (a grid row's orbit) of the branch"
    ds["branch_rows"] = (
        "branch",
        np.array([_rows_spanned(b, mubars, first) for b in branches], dtype=np.int32),
    )
    ds["branch_rows"].attrs["long_name"] = "grid rows within the mubar range of the branch"
    passed = grid_orbits or [[] for _ in branches]
    ds["branch_grid_orbits"] = (
        "branch",
        np.array(
            ["; ".join(f"{starts[k].mubar:.4g}/{starts[k].cycle} ({d:.2g})" for k, d in on)
             for on in passed],
            dtype=str,
        ),
    )  # fmt: skip
    ds["branch_grid_orbits"].attrs["long_name"] = (
        "grid orbits within reach_tol of the branch: mubar/cycle (relative distance)"
    )
    columns = {
        "start_cycle": (np.int32, "cycle index in its row's cycle file (-1: none)"),
        "start_row": (np.int32, "grid row of the orbit (0: the smallest mubar; -1: none)"),
        "start_mubar": (np.float64, "mubar of the orbit's row"),
        "start_nearest_branch": (np.int32, "branch followed before it nearest at its mubar"),
        "start_branch_distance": (np.float64, "relative distance of that branch there"),
        "start_distance_from": (str, "station (the branch's orbit at this mubar) or interpolated"),
        "start_status": (str, "followed, or why not"),
        "start_reason": (str, "the status with its numbers"),
        "start_residual": (np.float64, "relative residual of the converged orbit"),
        "start_max_turning_angle": (np.float64, "largest |turning angle| of the orbit [rad]"),
        "start_multipliers": (str, "its Floquet multipliers from the cycle search"),
    }
    fields = ("cycle", "row", "mubar", "nearest_branch", "branch_distance", "distance_from",
              "status", "reason", "residual", "max_turning_angle", "multipliers")  # fmt: skip
    for (name, (dtype, text)), field in zip(columns.items(), fields, strict=True):
        values = np.array([getattr(s, field) for s in starts], dtype=dtype)
        if dtype is np.float64:
            values[~np.isfinite(values)] = np.nan
        ds[name] = ("start", values)
        ds[name].attrs["long_name"] = text
    ds = ds.assign_coords(start=np.arange(len(starts)))
    for name in ("mubar", "bifurcation_mubar", "bifurcation_mubar_low", "bifurcation_mubar_high",
                 "start_mubar", "station_mubar"):  # fmt: skip
        ds[name].attrs["units"] = "1"
    ds.attrs["title"] = "filsim branches of the period-1 orbits of a sigma column"
    ds.attrs["summary"] = (
        "Every period-1 orbit converged in a sigma column and not on an earlier branch, "
        "followed along the column by pseudo-arclength in ln mubar (those of its lowest row "
        "up through it), with its stability, the bifurcations on it and the starts that were "
        "not followed (the straight fixed point, duplicates, orbits on earlier branches)."
    )
    return complete_cf(ds, {"start": "start index (a period-1 orbit of a grid row)"})
