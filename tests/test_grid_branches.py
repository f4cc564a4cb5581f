"""Period-1 orbits followed along a sigma column (filsim.orbits.grid_branches).

The starts of a row from hand-made cycle files of 8 beads (the straight filament,
a buckled shape and its image under the rotation by pi); the column's plan (which
rows' orbits start branches, in which directions and bounds, and which lie on an
earlier branch) with a follower that draws known families; and a buckled period-1
orbit of 32 beads at mubar 3.35e4 followed a few points up the column.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from cf_checks import assert_cf_attributes

from filsim.io import read_dataset, scene_attrs, write_dataset
from filsim.orbits.grid_branches import (
    BRANCH_DEFAULTS,
    CONTINUED,
    DUPLICATE,
    FOLLOWED,
    INTERPOLATED,
    NO_START,
    REACHED,
    STATION,
    STRAIGHT,
    STRAIGHT_ANGLE,
    branch_distance,
    branches_to_file,
    follow_column,
    row_bounds,
    row_starts,
    station_distance,
)
from filsim.orbits.maps import ShapeMap
from filsim.orbits.search import cycles_dataset
from filsim.orbits.shooting import CycleResult, periodic_orbit
from filsim.report.table2_entries import STRAIGHT_ANGLE as TABLE_STRAIGHT_ANGLE
from filsim.scene import Scene

N = 8
SCENE = {
    "filament": {"n_beads": N, "bead_diameter": 0.005, "mubar": 3.35e4},
    "flow": {"kind": "periodic_shear", "shear_rate": 2.0, "sigma": 1.0},
    "integrator": {"method": "rodas4", "rtol": 1e-10, "atol": 1e-10},
}


def orbit(angles, psi, floquet=(0.5,), residual=1e-11, period=1) -> CycleResult:
    z = np.concatenate([angles, np.ones(N - 1), [psi]])
    return CycleResult(z, period, residual, 3, np.asarray(floquet, np.complex128), True, "ok",
                       solved_period=period, orbit=np.tile(z, (period, 1)))  # fmt: skip


def cycle_file(tmp_path, name, results, mubar, sigma=1.0):
    scene = Scene.from_dict(SCENE).at_point(mubar, sigma, 1)
    attrs = scene_attrs(scene)
    ds = cycles_dataset(results, attrs, rest_length=float(attrs["derived.rest_length"]))
    return write_dataset(ds, tmp_path / f"{name}.nc")


def test_the_straight_criterion_is_the_classifications():
    assert STRAIGHT_ANGLE == TABLE_STRAIGHT_ANGLE


def test_starts_skip_the_straight_fixed_point_and_duplicates(tmp_path):
    """Straight: skipped with its reason. A buckled orbit: followed. The same orbit rotated
    by pi (psi + pi, a symmetry of the shear) and a second seed 1e-9 from it: duplicates.
    A period-2 orbit and a period-1 solve that met only 1e-7 are not starts."""
    bent = 0.2 * np.sin(np.linspace(0.3, 2.8, N - 2))
    files = [
        orbit(np.zeros(N - 2), 1.2, floquet=(1.0, 0.3)),
        orbit(bent, 1.2, floquet=(1.3, 0.4)),
        orbit(bent, 1.2 + math.pi),
        orbit(bent + 1e-9, 1.2),
        orbit(-bent, 0.4),  # the mirror image: another orbit
        orbit(bent, 0.9, period=2),
        orbit(0.5 * bent, 1.0, residual=1e-7),
    ]
    ds = read_dataset(cycle_file(tmp_path, "first", files, 3.35e4))
    starts, followed = row_starts(ds, BRANCH_DEFAULTS, row=2)
    assert [s.status for s in starts] == [STRAIGHT, FOLLOWED, DUPLICATE, DUPLICATE, FOLLOWED]
    assert [s.cycle for s in starts] == [0, 1, 2, 3, 4]
    assert {s.row for s in starts} == {2} and {s.mubar for s in starts} == {3.35e4}
    assert "straight filament" in starts[0].reason and "singular" in starts[0].reason
    assert starts[0].max_turning_angle <= STRAIGHT_ANGLE
    assert starts[0].multipliers == "1 0.3"
    assert "cycle 1" in starts[2].reason and "cycle 1" in starts[3].reason
    assert len(followed) == 2 and np.allclose(followed[0][: N - 2], bent)
    none, _ = row_starts(read_dataset(cycle_file(tmp_path, "none", files[5:], 3.35e4)), {})
    assert none == []


def test_a_column_whose_first_row_is_straight_gives_no_branch(tmp_path):
    first = cycle_file(tmp_path, "a", [orbit(np.zeros(N - 2), 1.5, floquet=(1.0, 0.03))], 3.35e4)
    second = cycle_file(tmp_path, "b", [], 4.47e4)
    lines = []
    ds = branches_to_file([second, first], {"max_points": 3}, tmp_path / "br.nc", lines.append)
    back = read_dataset(tmp_path / "br.nc")
    assert back.sizes["branch"] == 0 and back.sizes["start"] == 1
    assert str(back["start_status"].values[0]) == STRAIGHT
    assert float(back.attrs["branches.mubar_first"]) == 3.35e4
    assert back.attrs["branches.grid_mubar"] == "33500,44700"
    assert back.attrs["branches.param.max_points"] == 3
    assert "filsim_version" in back.attrs and any(STRAIGHT in line for line in lines)
    assert_cf_attributes(back)
    assert ds.sizes["bifurcation"] == 0
    with pytest.raises(ValueError, match="unknown branch settings"):
        follow_column([first], {"max_point": 3})
    other = cycle_file(tmp_path, "c", [], 4.47e4, sigma=0.75)
    with pytest.raises(ValueError, match="not one sigma column"):
        follow_column([first, other], {})
    (empty,), branches, _ = follow_column([second], {})
    assert empty.status == NO_START and empty.cycle == -1 and branches == []


def family(z, ratio):
    """The orbit ``z`` of one mubar on a made-up branch: its turning angles grow as
    sqrt(mubar), ``ratio`` being the mubar over z's."""
    out = np.array(z, dtype=np.float64)
    out[: N - 2] *= math.sqrt(ratio)
    return out


def drawing_follower(calls, fold=5.0e4, stations=True):
    """A follower that draws :func:`family` from the start in steps of 0.05 in ln mubar,
    in ln(mubar / mubar_first), to its first point outside the bounds or, from below
    ``fold``, to a made-up fold there, with the family's orbit at each station it passes
    (none without ``stations``); it records each call."""
    from filsim.orbits.arclength import Branch
    from filsim.orbits.bifurcations import BranchPoint

    def point(z, mubar, mubar_from, mubar_first, s):
        at = family(z, mubar / mubar_from)
        return BranchPoint(
            math.log(mubar / mubar_first), s, at[None], np.zeros(at.size + 1), at[None],
            np.array([0.5 + 0j]), 1, 1e-12, 2, 0.0,
        )  # fmt: skip

    def follow(scene, z, mubar_from, mubar_first, direction, settings):
        calls.append((mubar_from, direction, settings.bounds))
        branch = Branch(period=1, segments=[1])
        low, high = settings.bounds
        mubar, s = mubar_from, 0.0
        while True:
            if branch.points and stations:
                lo, hi = sorted((mubar, mubar * math.exp(-0.05 * direction)))
                branch.stations += [
                    point(z, v, mubar_from, mubar_first, s) for v in settings.stations
                    if lo < v < hi or v == mubar
                ]  # fmt: skip
            branch.points.append(point(z, mubar, mubar_from, mubar_first, s))
            if not low <= mubar <= high:
                branch.message = "left the bounds"
                return [branch]
            if mubar_from < fold <= mubar:
                branch.message = "fold"
                return [branch]
            mubar *= math.exp(0.05 * direction)
            s += 0.05

    return follow


def test_the_column_plan_chains_branches_through_the_rows(tmp_path):
    """Rows 3.35e4 to 1.67e5 of one family of orbits, a second orbit at 4.47e4 and the
    straight filament at 9.57e4. The first row's orbit goes up alone, to a fold at 5e4,
    passing the family's orbit at 4.47e4 (on it); the second orbit is followed down and
    up, one row each way; the family's orbit at 6.67e4, which no branch passes, down to
    4.47e4 and up to 9.57e4, its bound, where the family's orbit takes it on up through
    the last row, passing the orbit there (on it). All in ln(mubar / 3.35e4)."""
    bent = 0.2 * np.sin(np.linspace(0.3, 2.8, N - 2))
    z0 = orbit(bent, 1.2).z_star
    grid = [3.35e4, 4.47e4, 6.67e4, 9.57e4, 1.67e5]

    def on_family(i):
        return orbit(family(z0, grid[i] / grid[0])[: N - 2], 1.2)

    rows = [
        [orbit(bent, 1.2)],
        [on_family(1), orbit(-0.5 * bent, 0.3)],
        [on_family(2)],
        [on_family(3), orbit(np.zeros(N - 2), 0.5, floquet=(1.0,))],
        [on_family(4)],
    ]
    files = [
        cycle_file(tmp_path, f"r{i}", r, m) for i, (r, m) in enumerate(zip(rows, grid, strict=True))
    ]
    calls = []
    starts, branches, info = follow_column(files[::-1], {}, follow=drawing_follower(calls))
    assert [(s.row, s.cycle, s.status) for s in starts] == [
        (0, 0, FOLLOWED), (1, 0, REACHED), (1, 1, FOLLOWED), (2, 0, FOLLOWED),
        (3, 0, CONTINUED), (3, 1, STRAIGHT), (4, 0, REACHED),
    ]  # fmt: skip
    low = grid[0] * (1 - BRANCH_DEFAULTS["below"])
    assert calls == [
        (grid[0], 1.0, (low, grid[4])),
        (grid[1], 1.0, (low, grid[2])), (grid[1], -1.0, (low, grid[2])),
        (grid[2], 1.0, (grid[1], grid[3])), (grid[2], -1.0, (grid[1], grid[3])),
        (grid[3], 1.0, (grid[2], grid[4])),
    ]  # fmt: skip
    assert [s.branches for s in starts if s.branches] == [[0], [1, 2], [3, 4], [5]]
    assert [b.origin for b in branches] == [
        "mubar 33500, up", "mubar 44700, up", "mubar 44700, down", "mubar 66700, up",
        "mubar 66700, down", "mubar 95700, up",
    ]  # fmt: skip
    # on a branch: its station at the row holds the row's orbit; the branch is named
    assert starts[1].nearest_branch == 0 and starts[1].branch_distance < 1e-12
    assert starts[1].distance_from == STATION and "own orbit" in starts[1].reason
    assert starts[4].nearest_branch == 3 and "followed on up" in starts[4].reason
    assert starts[6].nearest_branch == 5 and "branch 5" in starts[6].reason
    # the second orbit is far from the first branch; nothing passes 6.67e4 before row 2
    assert starts[2].branch_distance > 0.1 and math.isinf(starts[3].branch_distance)
    assert branches[3].points[0].parameter == pytest.approx(math.log(grid[2] / grid[0]))
    # which grid orbits each branch passes, found afterwards: the branch down from 6.67e4
    # passes the family's orbit at 4.47e4, which the first branch took
    passed = [[k for k, _ in on] for on in info["grid_orbits"]]
    assert passed == [[0, 1], [2], [2], [3, 4], [1, 3], [4, 6]]
    ds = grid_branches_dataset_of(starts, branches, info)
    assert str(ds["branch_grid_orbits"].values[4]).startswith("4.47e+04/0 (")
    assert list(ds["branch_rows"].values) == [2, 1, 2, 2, 2, 2]  # 1: up from 4.47e4 to the fold
    assert list(ds["start_row"].values) == [0, 1, 1, 2, 3, 3, 4]
    assert np.isnan(ds["start_branch_distance"].values[0])
    assert [str(v) for v in ds["start_status"].values].count(REACHED) == 2
    # the distance of a point from a branch that does not reach its parameter
    assert math.isinf(branch_distance(ShapeMap(Scene.from_dict(SCENE)), branches[0], 1.0, z0))
    # with rows_around null every start may cover the whole column: none is taken on
    calls.clear()
    starts, _, _ = follow_column(files, {"rows_around": None}, follow=drawing_follower(calls))
    assert {bounds for _, _, bounds in calls} == {(low, grid[4])}
    assert CONTINUED not in {s.status for s in starts}


@pytest.mark.parametrize("stations", [True, False])
def test_a_rows_orbit_is_on_a_branch_by_the_branchs_own_orbit_at_that_row(tmp_path, stations):
    """An orbit 3e-3 (relative) from the branch's own orbit at its row is another orbit
    (beyond station_tol 1e-3): followed. Where the branch has no station at the row, the
    interpolation between its points stands in, and within reach_tol 5e-3 it counts as
    on the branch."""
    bent = 0.2 * np.sin(np.linspace(0.3, 2.8, N - 2))
    z0 = orbit(bent, 1.2).z_star
    grid = [3.35e4, 4.47e4]
    on = family(z0, grid[1] / grid[0])
    offset = np.zeros_like(on)
    offset[: N - 2] = 3e-3 * np.linalg.norm(on) / math.sqrt(N - 2)
    files = [
        cycle_file(tmp_path, "r0", [orbit(bent, 1.2)], grid[0]),
        cycle_file(tmp_path, "r1", [orbit((on + offset)[: N - 2], 1.2)], grid[1]),
    ]
    follower = drawing_follower([], stations=stations)
    starts, branches, info = follow_column(files, {}, follow=follower)
    assert starts[1].nearest_branch == 0
    assert starts[1].branch_distance == pytest.approx(3e-3, rel=1e-2 if stations else 0.2)
    if stations:
        assert starts[1].status == FOLLOWED and starts[1].distance_from == STATION
        assert [len(b.stations) for b in branches] == [1, 0, 1]  # row 1 up: no row above
        ds = grid_branches_dataset_of(starts, branches, info)
        assert list(ds["station_row"].values) == [1, 0]
        assert ds["station_mubar"].values == pytest.approx([grid[1], grid[0]], rel=1e-12)
        assert list(ds["start_distance_from"].values) == ["", STATION]
        # a branch's start counts as its orbit at the start's row, beside its stations
        fmap = ShapeMap(Scene.from_dict(SCENE))
        at_row = math.log(grid[1] / grid[0])
        start_z = branches[1].points[0].orbit[0]
        assert station_distance(fmap, branches[1], at_row, start_z) == 0.0
        assert math.isinf(station_distance(fmap, branches[1], 0.5 * at_row, start_z))
    else:
        assert starts[1].status == REACHED and starts[1].distance_from == INTERPOLATED
        assert "interpolated" in starts[1].reason


def grid_branches_dataset_of(starts, branches, info):
    from filsim.orbits.grid_branches import grid_branches_dataset

    return grid_branches_dataset(
        starts, branches, info["mubars"], info["sigma"], grid_orbits=info["grid_orbits"]
    )


def test_row_bounds():
    """From the lowest row with an orbit to follow: up through the column; from others,
    rows_around rows each way, the column's ends where those are past them."""
    grid = [1.0, 2.0, 4.0, 8.0, 16.0]
    p = BRANCH_DEFAULTS | {"below": 0.5, "above": 0.25}
    assert row_bounds(p, grid, 0, lead=True) == (0.5, 20.0)
    assert row_bounds(p, grid, 2, lead=True) == (2.0, 20.0)
    assert row_bounds(p, grid, 2) == (2.0, 8.0)
    assert row_bounds(p, grid, 1) == (0.5, 4.0)
    assert row_bounds(p | {"rows_around": 2}, grid, 3) == (2.0, 20.0)
    assert row_bounds(p | {"rows_around": None}, grid, 3) == (0.5, 20.0)
    with pytest.raises(ValueError, match="rows_around"):
        row_bounds(p | {"rows_around": 0}, grid, 3)


@pytest.mark.parametrize(
    ("jvp_integrator", "map_integrator"),
    [pytest.param(None, None, marks=pytest.mark.slow), ("ndf", None), (None, "ndf")],
)  # rodas4's dense Jacobians: 26 s; the NDF's: 7 s; the frozen NDF's map: 6 s
def test_a_buckled_orbit_followed_up_the_column(tmp_path, jvp_integrator, map_integrator):
    """32 beads at mubar 3.35e4 buckle into a stable period-1 orbit; it is followed up
    towards the next row, 4.47e4, in ln(mubar / 3.35e4), a few points: with rodas4's
    tangent, with the NDF's products and dense Jacobians (rodas4's residuals), and on
    the NDF's frozen-step map alone."""
    from filsim.io import run_to_dataset
    from filsim.simulate import simulate

    base = yaml.safe_load(open("config/config.yaml"))["scene"]
    scene = Scene.from_dict(base).at_resolution(32).at_point(3.35e4, 1.0, 300)
    scene = scene.replace({"integrator.rtol": 1e-8, "integrator.atol": 1e-8,
                           "initial.perturbation.amplitude": 1e-3})  # fmt: skip
    run = run_to_dataset(simulate(scene))
    fmap = ShapeMap(scene.replace({"integrator.rtol": 1e-10, "integrator.atol": 1e-10}))
    z = fmap.states(run["position"].values)[-1]
    found = periodic_orbit(fmap, z, 1, tol=1e-9, floquet=3)
    assert found.success and found.period == 1
    attrs = scene_attrs(fmap.scene)
    rest = float(attrs["derived.rest_length"])
    first = write_dataset(cycles_dataset([found], attrs, rest_length=rest), tmp_path / "a.nc")
    top = scene_attrs(fmap.scene.at_point(4.47e4, 1.0, 1))
    second = write_dataset(cycles_dataset([], top, rest_length=rest), tmp_path / "b.nc")
    params = {"max_points": 4, "step": 0.02, "max_step": 0.05, "locate_tol": 1e-2,
              "jvp_integrator": jvp_integrator, "map_integrator": map_integrator}  # fmt: skip
    ds = branches_to_file([first, second], params, tmp_path / "br.nc")
    assert ds.sizes["branch"] == 1 and str(ds["start_status"].values[0]) == FOLLOWED
    assert ds.sizes["point"] == 4 and str(ds["branch_message"].values[0]) == "4 points"
    mubar = ds["mubar"].values
    assert mubar[0] == pytest.approx(3.35e4, rel=1e-12)
    assert np.allclose(mubar, 3.35e4 * np.exp(ds["log_mubar_ratio"].values), rtol=1e-14)
    assert np.all(np.diff(ds["arclength"].values) > 0)
    assert np.all(ds["residual"].values <= 1e-9)
    # the start's multipliers are those of the search's orbit
    lead = abs(complex(ds["floquet_real"].values[0, 0], ds["floquet_imag"].values[0, 0]))
    assert lead == pytest.approx(abs(found.floquet[0]), rel=1e-4)
    if map_integrator:
        # at the start, rodas4's orbit and the NDF's differ by the integration error
        # (rtol 1e-10 over a period, times 1 / (1 - 0.989) near the multiplier 1: 9e-7)
        assert ds.attrs["branches.param.map_integrator"] == "ndf"
        start = ds["state"].values[0]
        assert np.linalg.norm(start - found.z_star) <= 1e-5 * np.linalg.norm(found.z_star)
    # rows spanned: the first, and the second only if the branch got above 4.47e4
    assert int(ds["branch_rows"].values[0]) == 1 + int(mubar.max() >= 4.47e4)
    assert str(ds["branch_origin"].values[0]) == "mubar 33500, up"
    if jvp_integrator == "ndf":
        # the same branch in ln(mubar / 3.0e4): the start at ln(3.35e4 / 3.0e4), every point
        # the same orbit at the same mubar (the parameter's difference step is that of p = 0)
        from filsim.orbits.filament_branches import filament_branches

        again = filament_branches(
            fmap.scene, z, 1, 3.35e4, settings=info_settings(ds, 3), log_mubar=True,
            log_reference=3.0e4, jvp_integrator="ndf",
        )[0]  # fmt: skip
        shifted = np.array([pt.parameter for pt in again.points]) - math.log(3.35e4 / 3.0e4)
        assert np.allclose(shifted, ds["log_mubar_ratio"].values[:3], rtol=0, atol=1e-9)
        assert np.allclose(again.points[-1].orbit[0], ds["state"].values[2], rtol=0, atol=1e-7)


def info_settings(ds, points):
    from filsim.orbits.arclength import ArclengthSettings

    return ArclengthSettings(
        step=0.02, max_step=0.05, locate_tol=1e-2, max_points=points, tol=1e-9,
        bounds=(3.35e4 * 0.5, 4.47e4),
    )  # fmt: skip


def test_dataset_and_figure_of_branches_in_log_parameter(tmp_path):
    """The logistic fixed point followed in ln(r / 2.8) from r = 2.8 and switched at its
    flip (r = 3) onto the 2-cycle: the dataset's mubar is 2.8 exp(parameter), the flip's
    bracket holds 3, the rows reached count the grid's rows below the branch's top, and
    the figure draws every point, coloured by stability, over given Theta data."""
    import matplotlib

    matplotlib.use("Agg")
    import xarray as xr

    from filsim.orbits.arclength import ArclengthSettings, follow_branches
    from filsim.orbits.bifurcations import PERIOD_DOUBLING
    from filsim.orbits.grid_branches import Start, grid_branches_dataset
    from filsim.orbits.maps import IteratedMap
    from filsim.report.figures import branch_figure

    def logistic(log_ratio):
        r = 2.8 * math.exp(log_ratio)
        return IteratedMap(lambda x: r * x * (1.0 - x), lambda x, v: r * (1.0 - 2.0 * x) * v)

    settings = ArclengthSettings(
        bounds=(-0.1, math.log(3.3 / 2.8)), locate_tol=1e-6,
        stations=(math.log(2.9 / 2.8), math.log(3.2 / 2.8)),
    )  # fmt: skip
    branches = follow_branches(logistic, np.array([0.6]), 1, 0.0, settings=settings,
                               switch_doublings=1)  # fmt: skip
    assert [b.period for b in branches] == [1, 2]
    starts = [Start(cycle=0, status=FOLLOWED, reason="", branches=[0, 1], mubar=2.8),
              Start(cycle=1, status=STRAIGHT, reason="a reason", mubar=2.8),
              Start(cycle=0, status=REACHED, reason="on branch 0", row=1, mubar=3.0)]  # fmt: skip
    grid = [2.8, 2.9, 3.2, 3.4]
    ds = grid_branches_dataset(starts, branches, grid, 1.0, {"title": "t"})
    write_dataset(ds, tmp_path / "b.nc")
    back = read_dataset(tmp_path / "b.nc")
    assert_cf_attributes(back)
    assert np.allclose(back["mubar"].values, 2.8 * np.exp(back["log_mubar_ratio"].values))
    (flip,) = np.flatnonzero(back["bifurcation_kind"].values == PERIOD_DOUBLING)[:1]
    assert back["bifurcation_mubar_low"].values[flip] <= 3.0
    assert back["bifurcation_mubar_high"].values[flip] >= 3.0
    spans = [back["mubar"].values[back["point_branch"].values == b] for b in (0, 1)]
    tops = [span.max() for span in spans]
    assert list(back["branch_rows"].values) == [
        sum(span.min() <= m <= span.max() for m in grid) for span in spans
    ]
    assert list(back["branch_start"].values) == [0, 0]
    assert [str(v) for v in back["start_status"].values] == [FOLLOWED, STRAIGHT, REACHED]
    # the summary table: one row per branch, one per start not followed
    from filsim.report.tables import write_branch_summary

    ds.attrs["branches.sigma"] = 1.0
    write_dataset(ds, tmp_path / "b.nc")
    rows = write_branch_summary([tmp_path / "b.nc"], tmp_path / "summary.csv")
    assert [(r["start_mubar"], r["start"], r.get("branch"), r["status"]) for r in rows] == [
        (2.8, 0, 0, FOLLOWED), (2.8, 0, 1, FOLLOWED), (2.8, 1, None, STRAIGHT),
        (3.0, 0, None, REACHED),
    ]  # fmt: skip
    first, doubled, skipped, reached = rows
    assert first["period"] == 1 and doubled["period"] == 2
    assert doubled["origin"].startswith("period doubling of branch 0")
    assert first["points"] + doubled["points"] == back.sizes["point"]
    assert first["mubar_low"] == pytest.approx(2.8) and first["mubar_high"] == tops[0]
    assert first["rows"] == f"{back['branch_rows'].values[0]} of 4"
    flip_text = f"period doubling at {back['bifurcation_mubar'].values[flip]:.4g} (-1"
    assert flip_text in first["bifurcations"]
    # the fixed point is stable below the flip and unstable above it
    assert 0.0 < float(first["stable_points"]) < 1.0
    assert first["end"] == branches[0].message and skipped["end"] == "a reason"
    assert reached["end"] == "on branch 0"
    # the stations at the rows 2.9 and 3.2: the fixed point's multiplier 2 - r, the
    # 2-cycle's 4 + 2r - r^2 (0.16 at 3.2)
    assert first["stations"] == "2.9 (stable); 3.2 (1 unstable)"
    assert doubled["stations"] == "3.2 (stable)"
    assert list(back["station_row"].values) == [1, 2, 2]
    assert (tmp_path / "summary.csv").read_text().startswith("sigma,start_mubar,start,status")
    theta = xr.Dataset({"theta": (("mubar", "sample"), np.zeros((2, 3)))},
                       coords={"mubar": [2.9, 3.1]})  # fmt: skip
    fig = branch_figure(back, theta)
    ax = fig.axes[0]
    drawn = sum(len(c.get_offsets()) for c in ax.collections)
    # every point once by stability, the 6 theta samples, one marker per bifurcation and
    # one per station
    stations = back.sizes["station"]
    assert drawn == back.sizes["point"] + 6 + back.sizes["bifurcation"] + stations
    assert "the branch converged at a grid row" in ax.get_legend_handles_labels()[1]
    labels = ax.get_legend_handles_labels()[1]
    assert "stable" in labels and "1 unstable multiplier" in labels
    # one start marker: the doubled branch leaves the first, it starts at no grid orbit
    (marks,) = [line for line in ax.lines if line.get_marker() == "s"]
    assert list(marks.get_xdata()) == [pytest.approx(2.8)]
    notes = " ".join(t.get_text() for t in fig.texts)
    assert "straight fixed point" in notes and "at mubar 2.8" in notes
    assert "mubar 3, cycle 0: on an earlier branch: on branch 0" in notes
    assert "branch 1 (period 2, period doubling of branch 0" in notes
