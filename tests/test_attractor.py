"""What a trajectory lives on (filsim.orbits.attractor): the measures on known cases.

Linear maps with known eigenvalues for the Floquet directions, the coordinates in
them and the tangent growth rates; hand-made filament states of 8 beads for the
shape measures and the three distances.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from filsim.orbits.attractor import (
    distances,
    floquet_coordinates,
    leading_floquet,
    real_basis,
    shape_measures,
    straightened,
    tangent_lyapunov,
)
from filsim.orbits.maps import IteratedMap, ShapeMap
from filsim.report.fig3 import _first_settled, _longest_run
from filsim.scene import Scene

N = 8


@pytest.fixture(scope="module")
def fmap() -> ShapeMap:
    scene = Scene.from_dict({"filament": {"n_beads": N, "bead_diameter": 0.005, "mubar": 3.35e4}})
    return ShapeMap(scene, jvp_method="fd")


def z_of(angles, psi, stretch=1.0):
    return np.concatenate([angles, np.full(N - 1, stretch), [psi]])


def linear_map(seed=0, n=30):
    """``x -> A x`` with eigenvalues 1.5, 1.2 +- 0.4i, 0.9 and the rest below 0.5."""
    rng = np.random.default_rng(seed)
    q = np.linalg.qr(rng.standard_normal((n, n)))[0]
    block = np.zeros((n, n))
    block[0, 0] = 1.5
    block[1:3, 1:3] = [[1.2, 0.4], [-0.4, 1.2]]
    block[3, 3] = 0.9
    block[4:, 4:] = np.diag(rng.uniform(-0.5, 0.5, n - 4))
    a = q @ block @ q.T
    return IteratedMap(lambda x: a @ x, lambda x, v: a @ v), a


def test_shape_measures_of_a_straight_and_a_bent_filament(fmap):
    psi = 1.1
    straight = z_of(np.zeros(N - 2), psi)
    bent = z_of(np.full(N - 2, 0.05), psi)
    m = shape_measures(fmap, np.stack([straight, bent]))
    a = fmap.rest_length
    assert m["kappa_L_max"][0] == 0.0
    assert m["kappa_L_max"][1] == pytest.approx(0.05 / a * fmap.scene.filament.length, rel=1e-12)
    assert m["orientation"][0] == pytest.approx(math.degrees(psi), abs=1e-10)
    assert m["theta"][0] == pytest.approx(0.0, abs=1e-12) and abs(m["theta"][1]) > 0.01
    assert np.array_equal(straightened(fmap, bent), straight)


def test_the_three_distances(fmap):
    """A bent state against itself: 0 in all three. Against the straight filament of its
    orientation: the state norm is |angles| / |z| (the bond lengths of about 1 set |z|),
    the curvature distance is undefined (NaN), the orientation differs by its rotation."""
    bent = z_of(0.02 * np.sin(np.arange(N - 2)), 0.7)
    d = distances(fmap, bent[None], bent)
    assert d["state"][0] == 0.0 and d["curvature"][0] == 0.0 and d["orientation"][0] == 0.0
    flat = straightened(fmap, bent)
    d = distances(fmap, bent[None], flat)
    assert d["state"][0] == pytest.approx(
        np.linalg.norm(bent[: N - 2]) / np.linalg.norm(flat), rel=1e-12
    )
    assert np.isnan(d["curvature"][0])
    turned = bent.copy()
    turned[-1] += math.radians(170.0)
    d = distances(fmap, turned[None], bent)
    assert d["orientation"][0] == pytest.approx(170.0, abs=1e-9)
    assert d["curvature"][0] == pytest.approx(0.0, abs=1e-12)
    # a 2 % bend of the curvature is 2 % in the curvature norm
    d = distances(fmap, z_of(1.02 * bent[: N - 2], 0.7)[None], bent)
    assert d["curvature"][0] == pytest.approx(0.02, rel=1e-10)


def test_leading_directions_and_coordinates_of_a_linear_map():
    lin, a = linear_map()
    values, vectors, count = leading_floquet(lin, np.zeros(30), n_eig=4, tol=1e-12)
    assert np.abs(values) == pytest.approx([1.5, math.hypot(1.2, 0.4), math.hypot(1.2, 0.4), 0.9])
    for lam, v in zip(values, vectors, strict=True):
        assert np.linalg.norm(a @ v - lam * v) <= 1e-9
    assert count > 4
    basis, labels = real_basis(values, vectors)
    assert basis.shape == (4, 30)  # v1, Re and Im of the pair, v4
    assert labels[0].startswith("v1 (real 1.5") and labels[1].startswith("Re v2")
    rng = np.random.default_rng(1)
    coeff = rng.standard_normal((5, 4))
    ref = rng.standard_normal(30)
    states = ref + coeff @ basis
    got, left_out = floquet_coordinates(lin, states, ref, basis)
    assert got == pytest.approx(coeff, abs=1e-10)
    assert np.all(left_out <= 1e-10)
    off = rng.standard_normal(30)
    off -= basis.T @ np.linalg.lstsq(basis.T, off, rcond=None)[0]  # orthogonal to the basis
    _, left_out = floquet_coordinates(lin, ref + off, ref, basis)
    assert left_out[0] == pytest.approx(1.0, abs=1e-12)


def test_tangent_growth_tends_to_the_leading_multiplier():
    """Along any trajectory of x -> A x the growth rates ln|A v_n| tend to ln 1.5; the
    error of their mean over the last half falls like (|1.2 + 0.4i| / 1.5)^n."""
    lin, _ = linear_map()
    states = np.zeros((120, 30))
    logs = tangent_lyapunov(lin, states)
    assert logs.size == 120
    assert logs[-1] == pytest.approx(math.log(1.5), abs=1e-3)
    assert np.mean(logs[60:]) == pytest.approx(math.log(1.5), abs=1e-3)
    assert abs(logs[10] - math.log(1.5)) > abs(logs[-1] - math.log(1.5))


def test_settling_and_runs():
    values = np.array([5.0, 3.0, 0.2, 2.0, 0.5, 0.1, 0.3])
    assert _first_settled(values, 1.0) == 4
    assert _first_settled(values, 10.0) == 0
    assert _first_settled(np.array([0.1, 2.0]), 1.0) is None
    assert _longest_run(np.array([1, 1, 0, 1, 1, 1, 0], bool)) == (3, 3)
    assert _longest_run(np.zeros(3, bool)) == (0, -1)


@pytest.mark.slow
def test_study_and_report_of_a_small_run(tmp_path):
    """A 32-bead run at mubar 3.35e4 (a stable buckled period-1 orbit), studied with
    short settings: the page's numbers are the study file's, and a rerun resumes from
    the kept stages."""
    import yaml

    from filsim.io import read_dataset, run_to_dataset, write_dataset
    from filsim.report.fig3 import fig3_report
    from filsim.simulate import simulate
    from filsim.studies.fig3 import fig3_study_to_file

    base = yaml.safe_load(open("config/config.yaml"))["scene"]
    scene = Scene.from_dict(base).at_resolution(32).at_point(3.35e4, 1.0, 120)
    scene = scene.replace({"initial.perturbation.amplitude": 1e-3})
    run = write_dataset(run_to_dataset(simulate(scene)), tmp_path / "run.nc")
    params = {
        "transient": 60, "p_max": 5, "orbit_mubar": 3.35e4, "n_eig": 4,
        "lyapunov_runs": [[80, 10, 1e-3]], "tangent_lyapunov": [80, 20, 1e-8],
        "within_period_starts": [100], "within_period_samples": 8,
    }  # fmt: skip
    ds = fig3_study_to_file([run], params, tmp_path / "s.nc", progress=None, work=tmp_path / "w")
    assert ds.attrs["fig3.orbit_success"] == 1 and ds.attrs["fig3.orbit_residual"] <= 1e-9
    assert ds.sizes["period_end"] == 121 and ds.sizes["return_period"] == 5
    # the orbit is stable here, so the tangent growth along the run is below 0
    assert abs(ds["orbit_floquet_real"].values[0]) < 1.0
    assert np.mean(ds["tangent_log_growth"].values[10:]) < 0.0
    again = fig3_study_to_file([run], params, tmp_path / "s2.nc", progress=None,
                               work=tmp_path / "w")  # fmt: skip
    assert np.array_equal(again["orbit_state"].values, ds["orbit_state"].values)
    assert again.attrs["fig3.orbit_s"] == ds.attrs["fig3.orbit_s"]  # read back, not redone
    text = fig3_report(tmp_path / "s.nc", tmp_path / "page.md", tmp_path / "fig.png")
    back = read_dataset(tmp_path / "s.nc")
    from cf_checks import assert_cf_attributes

    assert_cf_attributes(back)
    assert (tmp_path / "fig.png").stat().st_size > 10_000
    assert f"period end {int(back.attrs['fig3.orbit_seed_period_end'])}" in text
    assert f"{int(back.attrs['fig3.orbit_iterations'])} iterations" in text
    assert "does not settle near the straight filament" in text  # a buckled orbit
