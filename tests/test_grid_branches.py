"""Period-1 orbits followed up a sigma column (filsim.orbits.grid_branches).

The starts of a column from hand-made cycle files of 8 beads (the straight filament,
a buckled shape and its image under the rotation by pi), and, marked slow, a buckled
period-1 orbit of 32 beads at mubar 3.35e4 followed a few points up the column.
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
    DUPLICATE,
    FOLLOWED,
    NO_START,
    STRAIGHT,
    STRAIGHT_ANGLE,
    branches_to_file,
    column_starts,
    follow_column,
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
    starts, followed = column_starts(ds, BRANCH_DEFAULTS)
    assert [s.status for s in starts] == [STRAIGHT, FOLLOWED, DUPLICATE, DUPLICATE, FOLLOWED]
    assert [s.cycle for s in starts] == [0, 1, 2, 3, 4]
    assert "straight filament" in starts[0].reason and "singular" in starts[0].reason
    assert starts[0].max_turning_angle <= STRAIGHT_ANGLE
    assert starts[0].multipliers == "1 0.3"
    assert "cycle 1" in starts[2].reason and "cycle 1" in starts[3].reason
    assert len(followed) == 2 and np.allclose(followed[0][: N - 2], bent)
    none, _ = column_starts(read_dataset(cycle_file(tmp_path, "none", files[5:], 3.35e4)), {})
    assert [s.status for s in none] == [NO_START] and none[0].cycle == -1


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


@pytest.mark.parametrize(
    "jvp_integrator", [pytest.param(None, marks=pytest.mark.slow), "ndf"]
)  # rodas4's dense Jacobians: 26 s; the NDF's: 7 s
def test_a_buckled_orbit_followed_up_the_column(tmp_path, jvp_integrator):
    """32 beads at mubar 3.35e4 buckle into a stable period-1 orbit; it is followed up
    towards the next row, 4.47e4, in ln(mubar / 3.35e4), a few points: with rodas4's
    tangent, and with the NDF's products and dense Jacobians (rodas4's residuals)."""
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
              "jvp_integrator": jvp_integrator}  # fmt: skip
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
    # rows reached: the first, and the second only if the branch got above 4.47e4
    assert int(ds["branch_rows_reached"].values[0]) == 1 + int(mubar.max() >= 4.47e4)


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

    settings = ArclengthSettings(bounds=(-0.1, math.log(3.3 / 2.8)), locate_tol=1e-6)
    branches = follow_branches(logistic, np.array([0.6]), 1, 0.0, settings=settings,
                               switch_doublings=1)  # fmt: skip
    assert [b.period for b in branches] == [1, 2]
    starts = [Start(cycle=0, status=FOLLOWED, reason="", branches=[0, 1]),
              Start(cycle=1, status=STRAIGHT, reason="a reason")]  # fmt: skip
    grid = [2.8, 3.0, 3.2, 3.4]
    ds = grid_branches_dataset(starts, branches, grid, 1.0, {"title": "t"})
    write_dataset(ds, tmp_path / "b.nc")
    back = read_dataset(tmp_path / "b.nc")
    assert_cf_attributes(back)
    assert np.allclose(back["mubar"].values, 2.8 * np.exp(back["log_mubar_ratio"].values))
    (flip,) = np.flatnonzero(back["bifurcation_kind"].values == PERIOD_DOUBLING)[:1]
    assert back["bifurcation_mubar_low"].values[flip] <= 3.0
    assert back["bifurcation_mubar_high"].values[flip] >= 3.0
    tops = [back["mubar"].values[back["point_branch"].values == b].max() for b in (0, 1)]
    assert list(back["branch_rows_reached"].values) == [sum(m <= t for m in grid) for t in tops]
    assert list(back["branch_start"].values) == [0, 0]
    assert [str(v) for v in back["start_status"].values] == [FOLLOWED, STRAIGHT]
    # the summary table: one row per branch, one per start not followed
    from filsim.report.tables import write_branch_summary

    ds.attrs["branches.sigma"] = 1.0
    write_dataset(ds, tmp_path / "b.nc")
    rows = write_branch_summary([tmp_path / "b.nc"], tmp_path / "summary.csv")
    assert [(r["start"], r.get("branch"), r["status"]) for r in rows] == [
        (0, 0, FOLLOWED), (0, 1, FOLLOWED), (1, None, STRAIGHT)
    ]  # fmt: skip
    first, doubled, skipped = rows
    assert first["period"] == 1 and doubled["period"] == 2
    assert doubled["origin"].startswith("period doubling of branch 0")
    assert first["points"] + doubled["points"] == back.sizes["point"]
    assert first["mubar_low"] == pytest.approx(2.8) and first["mubar_high"] == tops[0]
    assert first["rows_reached"] == f"{back['branch_rows_reached'].values[0]} of 4"
    flip_text = f"period doubling at {back['bifurcation_mubar'].values[flip]:.4g} (-1"
    assert flip_text in first["bifurcations"]
    # the fixed point is stable below the flip and unstable above it
    assert 0.0 < float(first["stable_points"]) < 1.0
    assert first["end"] == branches[0].message and skipped["end"] == "a reason"
    assert (tmp_path / "summary.csv").read_text().startswith("sigma,start,status,branch")
    theta = xr.Dataset({"theta": (("mubar", "sample"), np.zeros((2, 3)))},
                       coords={"mubar": [2.9, 3.1]})  # fmt: skip
    fig = branch_figure(back, theta)
    ax = fig.axes[0]
    drawn = sum(len(c.get_offsets()) for c in ax.collections)
    # every point once by stability, the 6 theta samples, one marker per bifurcation
    assert drawn == back.sizes["point"] + 6 + back.sizes["bifurcation"]
    labels = ax.get_legend_handles_labels()[1]
    assert "stable" in labels and "1 unstable multiplier" in labels
    notes = " ".join(t.get_text() for t in fig.texts)
    assert "a reason" in notes and "branch 1 (period 2)" in notes
