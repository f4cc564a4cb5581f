"""The mixing study (filsim.mixing): dataset layout, statistics, round trip, CLI and figures.

All runs use the 16-bead filament of the smoke config at the paper's mixing
point (sigma 0.75, mubar 6.7e7) with 16 tracers for 3 periods: well under a
second each once compiled.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml

from filsim.cli import main
from filsim.io import read_dataset, write_dataset
from filsim.mixing import (
    SPEC_DEFAULTS,
    MixingError,
    mixing_scene,
    mixing_spec,
    mixing_statistics,
    run_mixing,
)
from filsim.mixing import advection as tr
from filsim.scene import Scene

ROOT = Path(__file__).resolve().parents[1]

TINY_SCENE = {
    "filament": {"n_beads": 16, "length": 1.28, "bead_diameter": 0.005},
    "initial": {"perturbation": {"amplitude": 1.0e-3}},
    "integrator": {"method": "rodas4", "rtol": 1.0e-5, "atol": 1.0e-5},
}
TINY_SPEC = {
    "mubar": 6.7e7,
    "sigma": 0.75,
    "spin_up_periods": 2,
    "periods": 3,
    "n_rings": 2,
    "per_ring": 8,
    "n_groups": 4,
    "n_blocks": 1,
    "tail_k_min": 5,
    "gof_samples": 5,
    "state_block_periods": 1,
    "snapshot_periods": [1, 2],
}


@pytest.fixture(scope="module")
def tiny() -> xr.Dataset:
    lines: list[str] = []
    ds = run_mixing(TINY_SCENE, TINY_SPEC, progress=lines.append)
    ds.attrs["_progress_lines"] = len(lines)
    return ds


def test_dataset_dims_variables_and_attrs(tiny):
    n = TINY_SPEC["n_rings"] * TINY_SPEC["per_ring"]
    p = TINY_SPEC["periods"]
    assert tiny.sizes["strobe"] == p + 1
    assert tiny.sizes["tracer"] == n
    assert tiny.sizes["cycle"] == p
    assert tiny.sizes["q"] == p + 1
    assert tiny.sizes["spin_up_strobe"] == TINY_SPEC["spin_up_periods"] + 1
    assert list(tiny["xyz"].values) == ["x", "y", "z"]
    assert tiny["tracer_position"].dims == ("strobe", "tracer", "xyz")
    assert tiny["filament_position"].dims == ("strobe", "bead", "component")
    assert tiny["displacement"].dims == ("cycle", "tracer", "xyz")
    assert tiny["ccdf_abs_displacement"].dims == ("xyz", "rank")
    assert tiny.sizes["rank"] == p * n
    # a length in the model's units: UDUNITS "1", the dimension beside it
    assert tiny["tracer_position"].attrs["units"] == "1"
    assert tiny["tracer_position"].attrs["model_units"] == "length"
    np.testing.assert_allclose(tiny["time"].values, np.arange(p + 1) * tiny.attrs["derived.period"])
    # the scene carries the spec's point; provenance, tolerances, counters, timings
    assert tiny.attrs["filament.mubar"] == pytest.approx(6.7e7)
    assert tiny.attrs["flow.sigma"] == pytest.approx(0.75)
    assert int(tiny.attrs["filament.n_beads"]) == 16
    for key in (
        "filsim_version",
        "git_revision",
        "scene_yaml",
        "tracers.rtol",
        "tracers.atol",
        "tracers.filament_rtol",
        "counter.n_steps",
        "counter.n_pairs",
        "close_encounters_total",
        "wall_time_spin_up_s",
        "wall_time_tracers_s",
        "velocity_time_share",
        "pairs_per_s",
        "msd.slope",
        "tail.z.exponential.parameter",
        "tail.x.power_law.parameter",
        "window.verdict",
    ):
        assert key in tiny.attrs, key
    assert tiny.attrs["status"] == 0
    assert tiny.attrs["counter.n_pairs"] == tiny.attrs["counter.n_velocity"] * n * 16
    assert 0.0 < tiny.attrs["velocity_time_share"] < 1.0
    assert tiny.attrs["pairs_per_s"] > 0
    # start, spin-up, seeding, each period, the run's summary, the state and the statistics
    assert tiny.attrs["_progress_lines"] == 6 + p


def test_tracers_start_on_rings_about_the_midpoint(tiny):
    fil0 = tiny["filament_position"].isel(strobe=0).values
    centre = tr.filament_midpoint(fil0)
    x0 = tiny["tracer_position"].isel(strobe=0).values
    radius = np.hypot(x0[:, 0] - centre[0], x0[:, 1] - centre[1])
    np.testing.assert_allclose(radius, tiny["initial_radius"].values, atol=1e-12)
    np.testing.assert_allclose(x0[:, 2], centre[2] + 0.02)
    # the spin-up's last state is where the tracer window starts
    assert tiny.attrs["spin_up.counter.n_steps"] > 0
    assert tiny["spin_up_theta"].values[-1] == tiny["filament_theta"].values[0]
    # the tracers move, and out of the plane
    assert np.abs(tiny["displacement"].values).max() > 0
    assert np.abs(tiny["displacement"].sel(xyz="z").values).max() > 0


def test_msd_is_recomputed_from_positions(tiny):
    x = tiny["tracer_position"].values
    rho = x - x[0]
    assert tiny["msd"].values[0] == 0.0
    np.testing.assert_allclose(tiny["msd"].values, np.mean(np.sum(rho**2, axis=2), axis=1))
    np.testing.assert_allclose(tiny["displacement"].values, np.diff(x, axis=0))
    np.testing.assert_allclose(tiny["msd_component"].sum("xyz").values, tiny["msd"].values)
    mean = rho.mean(axis=1)
    np.testing.assert_allclose(tiny["mean_displacement"].values, mean)
    np.testing.assert_allclose(
        tiny["msd_centred"].values, tiny["msd"].values - np.sum(mean**2, axis=1), atol=1e-18
    )
    # the CCDF of z is the sorted |dZ| with P(>= x) falling from 1 to 1/n
    dz = np.sort(np.abs(tiny["displacement"].sel(xyz="z").values.ravel()))
    np.testing.assert_array_equal(tiny["ccdf_abs_displacement"].sel(xyz="z").values, dz)
    prob = tiny["ccdf_probability"].values
    assert prob[0] == 1.0 and prob[-1] == pytest.approx(1.0 / prob.size)


def test_round_trip(tiny, tmp_path):
    path = write_dataset(tiny, tmp_path / "mixing.nc")
    back = read_dataset(path)
    xr.testing.assert_identical(back.drop_attrs(), tiny.drop_attrs())
    for key in ("msd.slope", "tracers.periods", "counter.n_steps", "scene_yaml"):
        assert back.attrs[key] == tiny.attrs[key]
    assert not list(tmp_path.glob(".*tmp"))


def test_statistics_of_a_known_walk(rng):
    steps = rng.normal(size=(64, 500, 3))
    x = np.concatenate([np.zeros((1, 500, 3)), np.cumsum(steps, axis=0)])
    stats = mixing_statistics(x, n_blocks=2)
    assert stats["slope"].estimate.value == pytest.approx(1.0, abs=0.1)
    assert stats["slope"].estimate.ci_low < 1.0 < stats["slope"].estimate.ci_high
    assert stats["msd"][0] == 0
    np.testing.assert_allclose(stats["msd"][16], 3 * 16, rtol=0.15)
    assert set(stats["tails"]) == {"x", "y", "z"}
    # Gaussian steps: an exponential tail fits far better than a power law
    assert stats["tails"]["z"]["exponential"].lr_z < -3
    # too short for a slope: no exception, None
    assert mixing_statistics(x[:2])["slope"] is None


def test_spec_and_scene_validation():
    assert mixing_spec({})["n_rings"] == 16
    with pytest.raises(ValueError, match="tracers.n_ring"):
        mixing_spec({"n_ring": 3})
    with pytest.raises(ValueError, match="tracers.periods"):
        mixing_spec({"periods": -1})
    with pytest.raises(ValueError, match="tracers.norm"):
        mixing_spec({"norm": "l1"})
    with pytest.raises(ValueError, match="tracers.controller"):
        mixing_spec({"controller": "pid"})
    with pytest.raises(ValueError, match="tracers.substep_fraction"):
        mixing_spec({"norm": "rms", "substep_fraction": 0.1})
    with pytest.raises(ValueError, match="tracers.snapshot_periods"):
        mixing_spec({"snapshot_periods": ["8T"]})
    assert mixing_spec({"snapshot_periods": 8})["snapshot_periods"] == [8]
    assert "bench" not in mixing_spec({"bench": {"periods": 1}})
    with pytest.raises(ValueError, match="tracers.initial"):
        mixing_spec({"initial": "/no/such/run.nc"})
    scene = Scene.from_dict(mixing_scene(TINY_SCENE, {"mubar": 1.0e6, "sigma": 1.25}))
    assert scene.derived().mubar == pytest.approx(1.0e6)
    assert scene.flow.sigma == 1.25
    kept = Scene.from_dict(mixing_scene(TINY_SCENE, {"mubar": None, "sigma": None}))
    assert kept.flow.sigma == Scene.from_dict(TINY_SCENE).flow.sigma


def test_schema_defaults_match_the_code():
    from filsim.mixing.bench import BENCH_DEFAULTS

    schema = yaml.safe_load((ROOT / "workflow" / "schemas" / "config.schema.yaml").read_text())
    props = schema["properties"]["tracers"]["properties"]
    # bench: rule tracers_bench's settings; points: more studies (mixing_points)
    assert set(props) == set(SPEC_DEFAULTS) | {"bench", "points"}
    for key, value in SPEC_DEFAULTS.items():
        assert props[key]["default"] == value, key
    bench = props["bench"]["properties"]
    assert set(bench) == set(BENCH_DEFAULTS)
    for key, value in BENCH_DEFAULTS.items():
        if key != "cases":
            assert bench[key]["default"] == value, key


def test_continues_from_a_run_file(tmp_path, tiny):
    from filsim.io import run_to_dataset
    from filsim.simulate import simulate

    scene = Scene.from_dict(mixing_scene(TINY_SCENE, TINY_SPEC)).replace({"record.periods": 2})
    write_dataset(run_to_dataset(simulate(scene)), tmp_path / "run.nc")
    spec = dict(TINY_SPEC, initial=str(tmp_path / "run.nc"), spin_up_periods=0, periods=1)
    ds = run_mixing(TINY_SCENE, spec)
    # the same state as the tiny run's spin-up end: the same first cycle
    np.testing.assert_allclose(
        ds["tracer_position"].isel(strobe=1).values,
        tiny["tracer_position"].isel(strobe=1).values,
        rtol=1e-12,
        atol=1e-15,
    )


def test_failure_keeps_the_partial_study(monkeypatch):
    calls = {"n": 0}
    real = tr.advect

    def failing(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 2:
            return real(*args, **dict(kwargs, max_steps=1))
        return real(*args, **kwargs)

    monkeypatch.setattr(tr, "advect", failing)
    with pytest.raises(MixingError, match="period 2") as info:
        run_mixing(TINY_SCENE, TINY_SPEC)
    ds = info.value.dataset
    assert ds.attrs["status"] != 0
    assert ds.attrs["periods_completed"] == 1
    assert ds.sizes["strobe"] == 2


def test_cli_writes_the_study_and_figures(tmp_path, capsys):
    spec = tmp_path / "spec.yaml"
    spec.write_text(yaml.safe_dump({"tracers": TINY_SPEC}))
    scene = tmp_path / "scene.yaml"
    scene.write_text(yaml.safe_dump(TINY_SCENE))
    out = tmp_path / "m.nc"
    prefix = tmp_path / "fig" / "m_"
    argv = ["tracers", "--spec", str(spec), "--scene", str(scene), "-o", str(out)]
    assert main([*argv, "--figure-prefix", str(prefix), "--threads", "1"]) == 0
    assert "period 3/3" in capsys.readouterr().err
    ds = read_dataset(out)
    assert ds.sizes["tracer"] == 16 and ds.attrs["status"] == 0
    assert ds.attrs["parallel_kernel"] == 0
    for name in ("tracers", "msd", "cpdf", "state"):
        path = Path(f"{prefix}{name}.png")
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_bad_spec_exits_2(tmp_path, capsys):
    spec = tmp_path / "spec.yaml"
    spec.write_text("periods: -3\n")
    assert main(["tracers", "--spec", str(spec), "-o", str(tmp_path / "m.nc")]) == 2
    assert "tracers.periods" in capsys.readouterr().err
    assert not (tmp_path / "m.nc").exists()
    assert main(["tracers", "--spec", str(tmp_path / "none.yaml"), "-o", "x.nc"]) == 2


def test_figures_are_drawn(tiny, tmp_path):
    from filsim.report.figures import (
        cpdf_figure,
        msd_figure,
        save_figure,
        tracer_snapshot_figure,
        window_state_figure,
    )

    snap = tracer_snapshot_figure(tiny, snapshots=[2, 8])  # 8 is beyond the run: left out
    assert len(snap.axes) == 2 * 2 + 1  # rows t = 0, 2T; two columns; the colour bar
    for name, fig in (
        ("snap", snap),
        ("default", tracer_snapshot_figure(tiny)),  # the run's snapshot_periods
        ("msd", msd_figure(tiny)),
        ("cpdf", cpdf_figure(tiny)),
        ("state", window_state_figure(tiny)),
    ):
        path = tmp_path / f"{name}.png"
        save_figure(fig, path)
        assert path.stat().st_size > 10_000


def test_analysis_reruns_from_the_run_file_alone(tiny, tmp_path):
    from filsim.mixing.study import analyse_mixing, analysis_spec, run_spec, run_tracers

    run = run_tracers(TINY_SCENE, TINY_SPEC)
    assert "msd" not in run and "filament_log_growth" in run
    path = write_dataset(run, tmp_path / "run.nc")
    again = analyse_mixing(read_dataset(path), analysis_spec(TINY_SPEC))
    # the same study as run_mixing's, statistics included
    np.testing.assert_array_equal(again["tracer_position"].values, tiny["tracer_position"].values)
    np.testing.assert_array_equal(again["msd"].values, tiny["msd"].values)
    assert again.attrs["msd.slope"] == tiny.attrs["msd.slope"]
    assert again.attrs["tracers.rtol"] == tiny.attrs["tracers.rtol"]
    assert again.attrs["counter.n_steps"] == tiny.attrs["counter.n_steps"]
    # an analysis key changes the statistics, not the run
    other = analyse_mixing(run, dict(analysis_spec(TINY_SPEC), n_groups=2))
    assert other.sizes["group"] == 2 and tiny.sizes["group"] == 4
    assert set(run_spec(TINY_SPEC)) & set(analysis_spec(TINY_SPEC)) == {"seed"}


def test_an_interrupted_run_goes_on_from_its_checkpoint(tmp_path, monkeypatch):
    from filsim.mixing.study import run_tracers

    spec = dict(TINY_SPEC, periods=4)
    checkpoint = tmp_path / "run.checkpoint.nc"
    calls = {"n": 0}
    real = tr.advect

    def failing(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 4:
            return real(*args, **dict(kwargs, max_steps=1))
        return real(*args, **kwargs)

    monkeypatch.setattr(tr, "advect", failing)
    with pytest.raises(MixingError):
        run_tracers(TINY_SCENE, spec, checkpoint=checkpoint, checkpoint_every=1)
    saved = read_dataset(checkpoint)
    assert saved.sizes["strobe"] == 4  # period ends 0..3
    monkeypatch.setattr(tr, "advect", real)
    lines: list[str] = []
    done = run_tracers(TINY_SCENE, spec, lines.append, checkpoint=checkpoint, checkpoint_every=1)
    assert any("resuming" in line for line in lines)
    assert not any("spin-up done" in line for line in lines)
    assert done.sizes["strobe"] == 5 and done.attrs["status"] == 0
    np.testing.assert_array_equal(done["tracer_position"].values[:4], saved["tracer_position"])
    assert done.attrs["counter.n_steps"] > saved.attrs["counter.n_steps"]
    assert not checkpoint.exists()  # a finished run leaves none
    # another run's checkpoint is not taken
    write_dataset(saved, checkpoint)
    lines.clear()
    run_tracers(TINY_SCENE, dict(spec, rtol=1e-7, periods=1), lines.append, checkpoint=checkpoint)
    assert any("another run" in line for line in lines)


def test_summary_rows_and_files(tiny, tmp_path):
    import csv

    from filsim.mixing.summary import COLUMNS, summary_rows, write_summary

    rows = {row["quantity"]: row for row in summary_rows(tiny)}
    # the keys a reader of the table (the claims ledger, say) looks up
    for key in (
        "periods",
        "window_state",
        "msd_slope",
        "msd_q_min",
        "msd_q_max",
        "tail_x_power_law_exponent",
        "tail_y_power_law_exponent",
        "tail_z_exponential_p",
    ):
        assert key in rows, key
    assert rows["periods"]["value"] == TINY_SPEC["periods"]
    assert rows["window_state"]["value"] in ("steady", "transient", "regular", "marginal")
    slope = rows["msd_slope"]
    assert slope["value"] == tiny.attrs["msd.slope"]
    lo, hi = slope["low"], slope["high"]
    assert slope["verdict"].startswith("1 is " + ("inside" if lo <= 1 <= hi else "outside"))
    assert rows["msd_q_max"]["value"] == tiny.attrs["msd.slope_q_max"]
    alpha = rows["tail_x_power_law_exponent"]
    assert alpha["value"] == tiny.attrs["tail.x.power_law.parameter"]
    assert rows["tail_z_exponential_p"]["value"] == tiny.attrs["tail.z.exponential.gof_p"]
    csv_path, md_path = write_summary(tiny, tmp_path / "s.csv", tmp_path / "s.md", "m.nc")
    with open(csv_path) as stream:
        table = list(csv.DictReader(stream))
    assert tuple(table[0]) == COLUMNS and len(table) == len(rows)
    written = {r["quantity"]: r for r in table}
    assert float(written["msd_slope"]["low"]) == pytest.approx(lo, rel=1e-5)  # 6 digits
    text = md_path.read_text()
    assert text.count("\n| ") == len(rows) + 2 and "`m.nc`" in text  # header, rule, rows


def test_bench_records_every_case(tmp_path):
    from filsim.mixing.bench import bench_spec, run_bench, write_bench_csv

    section = dict(
        TINY_SPEC,
        bench={
            "periods": 1,
            "warm_periods": 1,
            "velocity_repeats": 2,
            "cases": [{"controller": "standard"}, {"substep_fraction": 0.1, "threads": 2}],
        },
    )
    spec = bench_spec(section)
    assert spec["cases"][0] == {"controller": "standard", "substep_fraction": 0.0, "threads": 1}
    ds = run_bench(TINY_SCENE, spec)
    assert ds.sizes["case"] == 2
    n = TINY_SPEC["n_rings"] * TINY_SPEC["per_ring"]
    assert ds["n_pairs"].values[0] == ds["n_velocity"].values[0] * n * 16  # no sub-steps
    assert ds["substep_fraction"].values[1] == 0.1 and ds["threads"].values[1] == 2
    np.testing.assert_allclose(ds["pairs_per_s"], ds["n_pairs"] / ds["wall_time_s"])
    assert ds.attrs["velocity_serial_pairs_per_s"] > 0
    path = write_bench_csv(ds, tmp_path / "bench.csv")
    lines = path.read_text().splitlines()
    assert lines[0].startswith("# tracer advection cost") and len(lines) == 4
    with pytest.raises(ValueError, match="tracers.bench.cases"):
        bench_spec({"bench": {"cases": [{"tol": 1}]}})
