"""The phase grid, its robustness runs, the tolerance study and the fig.-4 analysis."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml

from filsim.dynamics.bifurcation import (
    SHORT_HOLD,
    attractor_period,
    explained_fraction,
    in_window,
    label_sequence,
    periods_summary,
    return_map_picks,
    runs_of,
    short_holds,
    window_edges,
)
from filsim.dynamics.periods import detect_period
from filsim.dynamics.phase_files import classify_point_to_file, classify_run_to_file
from filsim.dynamics.phase_grid import (
    BASE,
    LONG,
    fill_log_grid,
    label_source,
    log_values,
    max_log_step,
    phase_run_scene,
    variant_names,
    variant_scene,
)
from filsim.dynamics.phases import PHASES
from filsim.dynamics.robustness import (
    buckling_threshold,
    consensus,
    label_of,
    robustness_dataset,
    robustness_to_files,
)
from filsim.dynamics.tolerance import (
    choose_tolerance,
    loosest_per_point,
    orbit_distance,
    orbit_drift,
)
from filsim.io import read_dataset, run_to_dataset, write_dataset
from filsim.scene import Scene
from filsim.simulate import simulate

ROOT = Path(__file__).resolve().parents[1]
TABLE2_MUBAR = [3.35e4, 4.47e4, 6.67e4, 9.57e4, 1.67e5, 2.23e5, 3.35e5, 4.47e5]
TABLE2_MUBAR += [6.70e5, 9.57e5, 1.67e6, 2.23e6, 3.34e6, 6.67e6, 1.67e7, 3.35e7]


# --------------------------------------------------------------------------
# the grid
# --------------------------------------------------------------------------


def test_fill_log_grid_keeps_required_values_and_bounds_every_gap():
    values = fill_log_grid(TABLE2_MUBAR, 1.256e4, 8.37e7, 0.2)
    assert set(TABLE2_MUBAR) <= set(values)
    assert values[0] == 1.256e4 and values[-1] == 8.37e7
    assert values == sorted(values) and len(set(values)) == len(values)
    # fillers are rounded to 3 digits: a gap may exceed the step by that rounding only
    assert max_log_step(values) <= 0.2 + math.log10(1.005)
    # a gap already within the step gets no filler, a wider one the fewest that do
    assert fill_log_grid([2.0], 1.0, 4.0, 0.31) == [1.0, 2.0, 4.0]
    assert fill_log_grid([], 1.0, 100.0, 1.0) == [1.0, 10.0, 100.0]
    assert fill_log_grid([], 1.0, 100.0, 0.99) == [1.0, 4.64, 21.5, 100.0]
    # a required value outside the range widens it
    assert fill_log_grid([0.5, 200.0], 1.0, 100.0, 2.0) == [0.5, 1.0, 100.0, 200.0]
    assert fill_log_grid([1e3], 1.0, 10.0, 1.0) == [1.0, 10.0, 100.0, 1e3]
    with pytest.raises(ValueError, match="start < stop"):
        fill_log_grid([], 10.0, 1.0, 0.2)
    with pytest.raises(ValueError, match="max_step"):
        fill_log_grid([], 1.0, 10.0, 0.0)


def test_log_values_are_distinct_at_the_digits_they_need():
    zoom = log_values(3.0e5, 4.0e5, 200)
    assert len(zoom) == len(set(zoom)) == 200
    assert zoom[0] == 3.0e5 and zoom[-1] == 4.0e5
    ratios = np.diff(np.log(zoom))
    expected = math.log(4.0 / 3.0) / 199
    assert np.allclose(ratios, expected, rtol=0.1)
    # 3 digits are enough for a coarse range, and kept
    assert log_values(1e4, 1e6, 3) == [1e4, 1e5, 1e6]


def test_paper_config_covers_table_one_and_keeps_table_two_cells():
    """Fig. 2A spans table I's ranges with table II's cells among its points; fig. 4 is
    dense, with a zoom around the period-3 window near 3.35e5."""
    cfg = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    grid = cfg["phase_grid"]
    mubars = fill_log_grid(cfg["grid"]["mubar"], **grid["mubar"])
    assert len(mubars) >= 24 and mubars[0] == 1.256e4 and mubars[-1] == 8.37e7
    assert set(cfg["grid"]["mubar"]) <= set(mubars)
    assert len(grid["sigma"]) >= 8 and min(grid["sigma"]) == 0.5 and max(grid["sigma"]) == 3.0
    assert set(cfg["grid"]["sigma"]) <= set(grid["sigma"])
    assert grid["integrator"]["method"] == "ndf"
    fig4 = cfg["bifurcation"]
    assert fig4["mubar"]["num"] >= 400 and fig4["zoom"]["num"] >= 200
    assert fig4["zoom"]["start"] < 3.35e5 < fig4["zoom"]["stop"]


# --------------------------------------------------------------------------
# variant scenes
# --------------------------------------------------------------------------

SPEC = {
    "periods": 4,
    "long_factor": 2,
    "integrator": {"method": "ndf", "rtol": 1e-5, "atol": 1e-5},
    "variants": {
        "coarse": {"n_beads": 8},
        "tight": {"tol_factor": 0.1},
        "noise": {"set": {"initial.perturbation.noise": 1e-5, "initial.perturbation.seed": 1}},
    },
}
BASE_SCENE = {"filament": {"n_beads": 16, "bead_diameter": 0.005}}


def test_variant_scenes_change_one_thing_each():
    base = phase_run_scene(BASE_SCENE, SPEC, BASE, mubar=3.35e5, sigma=0.75)
    assert base.integrator.method == "ndf" and base.integrator.rtol == 1e-5
    assert base.record.periods == 8  # periods x long_factor: the long label reads it
    assert base.derived().mubar == pytest.approx(3.35e5) and base.flow.sigma == 0.75
    coarse = phase_run_scene(BASE_SCENE, SPEC, "coarse", mubar=3.35e5, sigma=0.75)
    assert coarse.filament.n_beads == 8 and coarse.record.periods == 4
    ratio = lambda s: s.filament.bead_diameter / s.derived().rest_length  # noqa: E731
    assert ratio(coarse) == pytest.approx(ratio(base), rel=1e-12)
    assert coarse.filament.length == base.filament.length
    assert coarse.derived().mubar == pytest.approx(base.derived().mubar, rel=1e-12)
    tight = phase_run_scene(BASE_SCENE, SPEC, "tight", mubar=3.35e5, sigma=0.75)
    assert tight.integrator.rtol == pytest.approx(1e-6) and tight.integrator.atol == 1e-6
    assert tight.filament == base.filament
    noise = phase_run_scene(BASE_SCENE, SPEC, "noise", mubar=3.35e5, sigma=0.75)
    assert noise.initial.perturbation.noise == 1e-5 and noise.initial.perturbation.seed == 1
    assert noise.integrator == base.integrator
    with pytest.raises(ValueError, match="no run of its own"):
        phase_run_scene(BASE_SCENE, SPEC, LONG, mubar=3.35e5, sigma=0.75)
    with pytest.raises(ValueError, match="no 'fine'"):
        phase_run_scene(BASE_SCENE, SPEC, "fine", mubar=3.35e5, sigma=0.75)
    with pytest.raises(ValueError, match="allowed"):
        variant_scene(Scene(), {"beads": 8})


def test_label_names_and_sources():
    assert variant_names(SPEC) == [BASE, LONG, "coarse", "tight", "noise"]
    assert variant_names(SPEC | {"long_factor": 1}) == [BASE, "coarse", "tight", "noise"]
    with pytest.raises(ValueError, match="reserved"):
        variant_names(SPEC | {"variants": {"long": {"n_beads": 8}}})
    assert label_source(SPEC, BASE) == (BASE, 4)
    assert label_source(SPEC, LONG) == (BASE, None)
    assert label_source(SPEC, "coarse") == ("coarse", None)


def test_base_label_is_the_shorter_run_bit_for_bit(tmp_path):
    """The base label judges the first `periods` periods of the long run: those are the
    states of a run of that length, to the bit, and so is the classification."""
    long_scene = phase_run_scene(BASE_SCENE, SPEC, BASE, mubar=3.35e5, sigma=1.0)
    short_scene = long_scene.at_point(periods=SPEC["periods"])
    long_run, short_run = simulate(long_scene), simulate(short_scene)
    assert long_run.strobe_positions.shape[0] == 9
    np.testing.assert_array_equal(long_run.strobe_positions[:5], short_run.strobe_positions)
    write_dataset(run_to_dataset(long_run), tmp_path / "long.nc")
    write_dataset(run_to_dataset(short_run), tmp_path / "short.nc")
    params = {"transient": 1, "max_period": 1}
    classify_run_to_file(tmp_path / "long.nc", params, tmp_path / "a.nc", periods=4)
    classify_run_to_file(tmp_path / "short.nc", params, tmp_path / "b.nc")
    a, b = read_dataset(tmp_path / "a.nc"), read_dataset(tmp_path / "b.nc")
    for name in ("phase", "period", "residual", "max_curvature_L", "settle_index"):
        assert a[name].values == b[name].values, name
    assert a.attrs["run_periods"] == 4 and a.attrs["run_periods_completed"] == 8
    with pytest.raises(ValueError, match="periods = 9"):
        classify_run_to_file(tmp_path / "long.nc", params, tmp_path / "c.nc", periods=9)
    # a point's labels stacked along `variant`: base and long both from the long run
    sources = [(BASE, tmp_path / "long.nc", 4), (LONG, tmp_path / "long.nc", None)]
    stacked = classify_point_to_file(sources, params, tmp_path / "point.nc")
    assert list(stacked["variant"].values) == [BASE, LONG]
    assert stacked["residual"].sel(variant=BASE) == b["residual"].values
    assert list(stacked["run_periods"].values) == [4, 8]
    assert read_dataset(tmp_path / "point.nc").attrs["flow.sigma"] == 1.0
    other = short_scene.at_point(mubar=3.0e5)
    write_dataset(run_to_dataset(simulate(other)), tmp_path / "other.nc")
    with pytest.raises(ValueError, match="the point's other runs"):
        classify_point_to_file(
            [*sources, ("coarse", tmp_path / "other.nc", None)], params, tmp_path / "bad.nc"
        )


# --------------------------------------------------------------------------
# consensus and tables
# --------------------------------------------------------------------------


def test_consensus_is_the_majority_and_ties_go_to_the_base_run():
    assert consensus(["complex", "periodic-3", "periodic-3"]) == ("periodic-3", 2)
    assert consensus(["complex", "periodic-3", "periodic-3", "complex"]) == ("complex", 2)
    # the base run is not among the tied: the first of them in order
    assert consensus(["buckled", "complex", "periodic-3", "periodic-3", "complex"]) == (
        "complex",
        2,
    )
    assert consensus(["", "straight", "buckled"], base_index=0) == ("straight", 1)
    assert consensus(["", ""]) == ("", 0)
    assert label_of("periodic", 3) == "periodic-3"
    assert label_of("complex_transient", 2) == "complex_transient"
    with pytest.raises(ValueError):
        label_of("chaotic", 0)


def _point_file(mubar, sigma, per_run):
    """A point's label file as classify_point_to_file writes it: per_run is
    [(variant, phase, period, valid, n_beads, rtol)]."""
    parts = []
    for _variant, phase, period, valid, n_beads, rtol in per_run:
        scalars = {
            "phase": phase,
            "phase_code": np.int8(PHASES.index(phase)),
            "period": np.int32(period),
            "residual": 1e-3,
            "settle_index": np.int32(200),
            "max_curvature_L": 0.0 if phase == "straight" else 5.0,
            "theta_period": np.int32(period),
            "valid": np.int8(valid),
            "lyapunov_exponent": np.nan,
            "run_wall_time_s": 2.0,
            "run_periods": np.int32(600),
            "run_periods_completed": np.int32(600),
            "run_n_beads": np.int32(n_beads),
            "run_rtol": rtol,
            "run_noise": 0.0,
            "run_seed": np.int32(0),
        }
        parts.append(xr.Dataset({k: ((), v) for k, v in scalars.items()}))
    ds = xr.concat(parts, dim="variant").assign_coords(variant=[r[0] for r in per_run])
    ds.attrs.update({"filament.mubar": mubar, "flow.sigma": sigma, "phases.tol": 0.01})
    return ds


def _synthetic_grid():
    """Two sigma columns of three mubar: straight, then buckling; two points disagree."""
    labels = {
        (1.0, 1e4): [("straight", 1)] * 3,
        (1.0, 3e4): [("straight", 1), ("buckled", 1), ("straight", 1)],
        (1.0, 1e5): [("buckled", 1)] * 3,
        (2.0, 1e4): [("straight", 1)] * 3,
        (2.0, 3e4): [("buckled", 1)] * 3,
        (2.0, 1e5): [("complex", 0), ("periodic", 3), ("periodic", 3)],
    }
    points = []
    for (sigma, mubar), per_run in labels.items():
        runs = []
        for variant, (phase, period) in zip((BASE, "fine", "tight"), per_run, strict=True):
            n_beads = 32 if variant == "fine" else 16
            rtol = 1e-7 if variant == "tight" else 1e-6
            valid = 0 if (variant == "fine" and mubar == 1e5 and sigma == 2.0) else 1
            runs.append((variant, phase, period, valid, n_beads, rtol))
        points.append(_point_file(mubar, sigma, runs))
    return points


def test_robustness_dataset_records_consensus_agreement_and_what_changed():
    ds = robustness_dataset(_synthetic_grid(), [BASE, "fine", "tight"])
    assert ds["label"].dims == ("variant", "sigma", "mubar")
    at = ds.sel(sigma=1.0, mubar=3e4)
    assert str(at["consensus"].values) == "straight" and int(at["n_agreeing"]) == 2
    assert int(at["agree"]) == 0 and str(at["changed_by"].values) == "fine"
    at = ds.sel(sigma=2.0, mubar=1e5)
    # the majority, not the base run, gives the consensus
    assert str(at["consensus"].values) == "periodic-3" and int(at["period"]) == 3
    assert int(at["phase_code"]) == PHASES.index("periodic")
    assert str(at["label"].sel(variant=BASE).values) == "complex"
    assert int(at["run_phase_code"].sel(variant=BASE)) == PHASES.index("complex")
    assert str(at["changed_by"].values) == "fine,tight"
    assert int(at["valid"]) == 0 and int(ds["valid"].sel(sigma=1.0, mubar=1e4)) == 1
    assert int(ds["agree"].sum()) == 4
    assert ds.attrs["robust_fraction"] == pytest.approx(4 / 6)
    with pytest.raises(ValueError, match="two label files"):
        robustness_dataset(_synthetic_grid() + _synthetic_grid()[:1], [BASE, "fine", "tight"])
    # a run missing at one point: that point's labels do not all agree
    partial = _synthetic_grid()
    partial[0] = partial[0].isel(variant=[0, 1])
    ds = robustness_dataset(partial, [BASE, "fine", "tight"])
    at = ds.sel(sigma=1.0, mubar=1e4)
    assert int(at["n_runs"]) == 2 and int(at["agree"]) == 0
    assert str(at["label"].sel(variant="tight").values) == ""
    # a point with no run at all is NaN on the grid, not a phase
    ds = robustness_dataset(_synthetic_grid()[1:], [BASE, "fine", "tight"])
    assert np.isnan(float(ds["phase_code"].sel(sigma=1.0, mubar=1e4)))
    assert int(ds["n_runs"].sel(sigma=1.0, mubar=1e4)) == 0
    with pytest.raises(ValueError, match="not one of"):
        robustness_dataset(_synthetic_grid(), [BASE, "fine"])


def test_buckling_threshold_brackets_the_first_bent_point():
    ds = robustness_dataset(_synthetic_grid(), [BASE, "fine", "tight"])
    by_sigma = {r["sigma"]: r for r in buckling_threshold(ds)}
    assert by_sigma[1.0]["straight_below"] == 3e4 and by_sigma[1.0]["buckled_from"] == 1e5
    assert by_sigma[2.0]["straight_below"] == 1e4 and by_sigma[2.0]["buckled_from"] == 3e4
    # the finer run alone puts sigma 1's threshold one grid point lower
    fine = buckling_threshold(ds.sel(variant="fine"), labels="label")
    assert fine[0]["straight_below"] == 1e4 and fine[0]["buckled_from"] == 3e4


def test_robustness_tables(tmp_path):
    paths = []
    for k, ds in enumerate(_synthetic_grid()):
        paths.append(write_dataset(ds, tmp_path / f"label{k}.nc"))
    names = ["robustness_csv", "robustness_md", "buckling_csv", "buckling_md"]
    out = {n: tmp_path / f"{n}.{n.split('_')[1]}" for n in names}
    robustness_to_files(paths, [BASE, "fine", "tight"], output=tmp_path / "phases.nc", **out)
    rows = out["robustness_csv"].read_text().splitlines()
    assert rows[0] == "mubar,sigma,consensus,agree,agreeing,base,fine,tight,changed_by"
    assert len(rows) == 1 + 6
    assert '1e+05,2,periodic-3,no,2/3,complex,periodic-3,periodic-3,"fine,tight"' in rows
    assert "3e+04,2,buckled,yes,3/3,buckled,buckled,buckled," in rows
    text = out["robustness_md"].read_text()
    assert "4 of 6 points" in text and "66.7 % robust" in text
    disagreeing = text.split("disagree (")[1].split("Every point")[0]
    assert disagreeing.count("| no |") == 2
    # what each run changes, read from the runs' settings
    assert "| fine | N = 32 | 2 |" in text and "| tight | rtol 1e-07 | 1 |" in text
    assert "| 1 | 3e+04 | 1e+05 | 2 | 0 |" in out["buckling_md"].read_text()


# --------------------------------------------------------------------------
# windows and return maps (logistic map: known bifurcation points)
# --------------------------------------------------------------------------


def logistic_period(r, n=6000, transient=5000):
    x = np.empty(n)
    x[0] = 0.3
    for i in range(1, n):
        x[i] = r * x[i - 1] * (1.0 - x[i - 1])
    found = detect_period(x, tol=1e-6, max_period=64, transient=transient)
    return found.period


def test_window_edges_bracket_the_logistic_period_three_window():
    """The period-3 window of x -> r x (1 - x) opens at r = 1 + sqrt(8) (tangent
    bifurcation) and its 3-cycle doubles at r = 3.8415 (its multiplier, -4 r^2 + ...,
    reaches -1 there); the edges found must bracket both."""
    r = np.round(np.arange(3.820, 3.850, 0.0005), 6)
    periods = [logistic_period(v) for v in r]
    edge = window_edges(r, periods, target=3, near=3.835)
    opens, doubles = 1.0 + math.sqrt(8.0), 3.841499
    step = 0.0005
    assert edge["below"] < opens <= edge["first"] + 1e-12
    assert edge["first"] - opens < 2 * step
    assert edge["last"] < doubles <= edge["above"]
    assert edge["below_period"] == 0 and edge["above_period"] == 6
    wide = window_edges(r, periods, target=3, near=3.835, doublings=True)
    assert wide["last"] > edge["last"] and 6 in wide["periods_inside"]
    assert window_edges(r, periods, target=5) is None


def test_window_helpers():
    assert in_window(3, 3) and in_window(12, 3) and not in_window(9, 3) and not in_window(0, 3)
    assert runs_of([False, True, True, False, True]) == [(1, 2), (4, 4)]
    assert label_sequence([0, 0, 3, 3, 3, 6, 0]) == [(0, 2), (3, 3), (6, 1), (0, 1)]
    assert attractor_period("complex", 0) == 0
    assert attractor_period("complex_transient", 4) == 4
    assert attractor_period("straight", 1) == 1
    # the stretch nearest to `near` is chosen, not the longest
    edge = window_edges([1, 2, 3, 4, 5, 6], [3, 3, 3, 0, 3, 0], 3, near=5.0)
    assert (edge["first"], edge["last"], edge["below"], edge["above"]) == (5, 5, 4, 6)
    with pytest.raises(ValueError, match="increasing"):
        window_edges([2, 1], [3, 3])


def test_explained_fraction_tells_a_map_from_noise():
    rng = np.random.default_rng(5)
    x = np.empty(5000)
    x[0] = 0.3
    for i in range(1, x.size):
        x[i] = 3.9 * x[i - 1] * (1.0 - x[i - 1])
    assert explained_fraction(x) > 0.99
    noise = rng.uniform(size=5000)
    assert explained_fraction(noise) < 0.02
    # a two-dimensional map seen through one coordinate lies in between
    h = np.zeros((5000, 2))
    h[0] = (0.1, 0.1)
    for i in range(1, 5000):
        h[i] = (1.0 - 1.4 * h[i - 1, 0] ** 2 + h[i - 1, 1], 0.3 * h[i - 1, 0])
    assert explained_fraction(noise) < explained_fraction(h[100:, 0]) < explained_fraction(x)
    assert math.isnan(explained_fraction(np.ones(10)))


def test_return_map_picks_spread_over_the_complex_points():
    codes = np.array([1, 3, 3, 3, 2, 3, 3, 3, 3, 1], dtype=np.int8)
    ds = xr.Dataset({"phase_code": ("mubar", codes)}, coords={"mubar": np.geomspace(1, 1e9, 10)})
    picks = return_map_picks(ds, 3)
    assert picks == [1, 5, 8]
    assert return_map_picks(ds, 20) == [1, 2, 3, 5, 6, 7, 8]


# --------------------------------------------------------------------------
# tolerance study
# --------------------------------------------------------------------------


def test_orbit_distance_aligns_the_cycle():
    assert orbit_distance([0.7, -0.9, -0.7], [-0.9, -0.7, 0.7]) == 0.0
    assert orbit_distance([0.7, -0.9, -0.7], [-0.89, -0.7, 0.71]) == pytest.approx(0.01)
    assert math.isnan(orbit_distance([0.1, 0.2], [0.1, 0.2, 0.3]))
    assert math.isnan(orbit_distance([], []))


def test_choose_tolerance_takes_the_loosest_that_meets_the_target():
    tol = [1e-5, 1e-6, 1e-7, 1e-8]
    moved = np.array([[3e-2, 1e-2], [4e-3, 2e-3], [5e-4, 2e-4], [np.nan, np.nan]])
    changed = np.array([[1, 0], [0, 0], [0, 0], [-1, -1]], dtype=np.int8)
    ds = xr.Dataset(
        {
            "delta_theta_next": (("tolerance", "point"), moved),
            "label_changed_next": (("tolerance", "point"), changed),
        },
        coords={"tolerance": tol},
    )
    assert choose_tolerance(ds, 1e-3)["tolerance"] == 1e-7
    assert choose_tolerance(ds, 5e-3)["tolerance"] == 1e-6
    assert choose_tolerance(ds, 5e-3)["max_delta_theta"] == 4e-3
    assert math.isnan(choose_tolerance(ds, 1e-4)["tolerance"])
    # per point: the first point meets 1e-3 from 1e-7 on, the second from 1e-7 too;
    # 3e-3 separates them
    assert list(loosest_per_point(ds, 1e-3)) == [1e-7, 1e-7]
    assert list(loosest_per_point(ds, 3e-3)) == [1e-7, 1e-6]
    # a step with no settled orbit to compare shows nothing, and is passed over
    ds["delta_theta_next"][0] = np.nan
    assert choose_tolerance(ds, 1.0)["tolerance"] == 1e-6
    assert np.isnan(loosest_per_point(ds.isel(tolerance=[0, 3]), 1.0)).all()


def test_orbit_drift_is_the_change_over_the_last_period():
    theta = np.concatenate([np.tile([0.5, -0.5, 0.1], 5), [0.5, -0.5, 0.1001]])
    assert orbit_drift(theta, 3) == pytest.approx(1e-4)
    assert orbit_drift(np.tile([0.5, -0.5, 0.1], 5), 3) == 0.0
    assert math.isnan(orbit_drift(theta, 0)) and math.isnan(orbit_drift(theta[:5], 3))


# --------------------------------------------------------------------------
# figures
# --------------------------------------------------------------------------


def test_phase_diagram_uses_the_papers_markers_and_marks_disagreement():
    from matplotlib.collections import PathCollection

    from filsim.report.figures import label_style, phase_diagram_figure

    assert [label_style(k)[0] for k in ("straight", "buckled", "complex")] == ["o", "v", "*"]
    assert [label_style(f"periodic-{p}")[0] for p in (2, 3, 4)] == ["s", "<", ">"]
    assert label_style("complex_transient")[0] == "D"
    ds = robustness_dataset(_synthetic_grid(), [BASE, "fine", "tight"])
    fig = phase_diagram_figure(ds)
    ax = fig.axes[0]
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend[:2] == ["runs disagree (number: runs that changed it)", "straight"]
    assert "periodic, n = 3" in legend and "a run crossed itself" in legend
    # the axes fit the data: log mubar around the grid, sigma ticks at the grid's values
    assert ax.get_xscale() == "log"
    lo, hi = ax.get_xlim()
    assert lo < 1e4 < 1e5 < hi and hi / 1e5 < 1.5 and 1e4 / lo < 1.5
    assert list(ax.get_yticks()) == [1.0, 2.0]
    # the self-crossing mark is small and beside the marker, above the phase markers
    rings, *phases, crossing = [c for c in ax.collections if isinstance(c, PathCollection)]
    assert rings.get_offsets().shape[0] == 2
    assert crossing.get_sizes()[0] < min(c.get_sizes()[0] for c in phases)
    x, y = crossing.get_offsets()[0]
    assert x != 1e5 and y != 2.0


def test_theta_map_draws_the_orbit_above_its_cobweb():
    from filsim.report.figures import theta_map_figure

    theta = np.tile([0.74, -0.90, -0.73], 40)
    run = xr.Dataset({"theta": ("strobe", theta)})
    run.attrs.update(
        {
            "derived.mubar": 3.35e5,
            "flow.sigma": 0.75,
            "filament.n_beads": 256,
            "integrator": "ndf",
            "integrator.rtol": 1e-7,
        }
    )
    fig = theta_map_figure(run, transient=10)
    ax = fig.axes[1]
    lines = {line.get_label(): line for line in ax.get_lines()}
    points, web = lines[r"$(\Theta_n, \Theta_{n+1})$"], lines["cobweb"]
    assert points.get_zorder() > web.get_zorder() and points.get_markersize() >= 5


def test_bifurcation_and_return_map_figures():
    from filsim.report.figures import bifurcation_figure, theta_return_map_figure

    rng = np.random.default_rng(1)
    mubar = np.geomspace(1e4, 1e5, 12)
    theta = rng.uniform(-1, 1, size=(12, 50))
    periods = np.array([1, 1, 2, 2, 4, 0, 0, 3, 3, 6, 0, 0])
    codes = np.where(periods == 0, PHASES.index("complex"), PHASES.index("periodic"))
    ds = xr.Dataset(
        {
            "theta": (("mubar", "sample"), theta),
            "attractor_period": ("mubar", periods),
            "phase_code": ("mubar", codes),
        },
        coords={"mubar": mubar, "sample": np.arange(50)},
        attrs={"flow.sigma": 2.0, "keep": 20},
    )
    phases = robustness_dataset(_synthetic_grid(), [BASE, "fine", "tight"])
    window = window_edges(mubar, periods, 3, near=5e4)
    fig = bifurcation_figure(ds, zoom=ds, phases=phases, window=window)
    main, strip, zoom = fig.axes[:3]
    assert "paper: periods 2, 4, 3 and chaos" in main.get_title()
    assert "here: periods 1, 2, 3, 4, 6, chaos at 4 values" in main.get_title()
    # fig. 2A's consensus at this sigma along the axis, one marker per grid point
    assert sum(c.get_offsets().shape[0] for c in strip.collections) == 3 + 1  # + one ring
    # small translucent markers, the last `keep` samples of each mubar
    scatter = main.collections
    assert max(c.get_alpha() for c in scatter) < 0.5 and max(c.get_sizes()[0] for c in scatter) < 3
    assert sum(c.get_offsets().shape[0] for c in scatter) == 12 * 20
    assert "window from" in zoom.get_title()
    fig = theta_return_map_figure(ds, count=3)
    assert len(fig.axes) == 3
    assert "explained by" in fig.axes[0].get_title()


# --------------------------------------------------------------------------
# the files: CF and ACDD, as every filsim file
# --------------------------------------------------------------------------


def _cf_clean(path):
    from cf_checks import assert_cf_attributes, checker_messages

    assert_cf_attributes(read_dataset(path))
    try:
        import compliance_checker  # noqa: F401
    except ImportError:
        return
    messages = checker_messages(path)
    assert messages["errors"] == [], messages["errors"]


def test_phase_grid_files_follow_cf(tmp_path):
    """The stacked labels of a point, fig. 2A's dataset, the tolerance study and the
    Theta files, written from two small runs at two tolerances."""
    from filsim.dynamics.bifurcation import bifurcation_to_file
    from filsim.dynamics.tolerance import tolerance_to_files

    paths = []
    for tol in (1e-4, 1e-5):
        scene = phase_run_scene(BASE_SCENE, SPEC, "coarse", mubar=3.35e4, sigma=1.0)
        scene = scene.replace({"integrator.rtol": tol, "integrator.atol": tol})
        paths.append(write_dataset(run_to_dataset(simulate(scene)), tmp_path / f"r{tol:g}.nc"))
    params = {"transient": 1, "max_period": 1}
    sources = [(BASE, paths[0], 3), (LONG, paths[0], None), ("tight", paths[1], None)]
    classify_point_to_file(sources, params, tmp_path / "point.nc", base_output=tmp_path / "base.nc")
    _cf_clean(tmp_path / "point.nc")
    _cf_clean(tmp_path / "base.nc")
    assert read_dataset(tmp_path / "base.nc").attrs["run_periods"] == 3
    out = {
        "robustness_csv": tmp_path / "r.csv",
        "robustness_md": tmp_path / "r.md",
        "buckling_csv": tmp_path / "b.csv",
        "buckling_md": tmp_path / "b.md",
    }
    robustness_to_files(
        [tmp_path / "point.nc"], [BASE, LONG, "tight"], output=tmp_path / "phases.nc", **out
    )
    _cf_clean(tmp_path / "phases.nc")
    tolerance_to_files(
        paths,
        1,
        1e-3,
        output=tmp_path / "tol.nc",
        csv_path=tmp_path / "t.csv",
        md_path=tmp_path / "t.md",
        phases=params,
    )
    _cf_clean(tmp_path / "tol.nc")
    bifurcation_to_file(paths[:1], 1, tmp_path / "theta.nc", phases=params, keep=2)
    _cf_clean(tmp_path / "theta.nc")


def test_a_periodic_end_held_briefly_is_counted_apart():
    """A run that ends periodic only in its last SHORT_HOLD periods is flagged (near the
    period-3 window such an end is often a laminar stretch of intermittent chaos)."""
    periods = 600
    ds = xr.Dataset(
        {
            "attractor_period": ("mubar", np.array([3, 3, 0, 6, 1])),
            "settle_index": (
                "mubar",
                np.array([210, periods - SHORT_HOLD + 1, -1, periods - SHORT_HOLD, 200]),
            ),
        },
        coords={"mubar": [1.0, 2.0, 3.0, 4.0, 5.0]},
        attrs={"run_periods": periods},
    )
    assert short_holds(ds).tolist() == [False, True, False, False, False]
    rows = {row[0]: row for row in periods_summary(ds)}
    assert rows["period 3"][1:3] == [2, 1]
    assert rows["period 6"][1:3] == [1, 0]
    assert rows["chaos"][1:3] == [1, ""]
