"""The NDF's tangent (filsim.integrate.bdf.advance with tangents, filsim.strobe.tangent_period_map):
the state is the period map's to the bit, and the tangent is the derivative of that same
discrete map."""

from __future__ import annotations

import numpy as np
import pytest

from filsim.orbits.maps import ShapeMap
from filsim.scene import Scene
from filsim.strobe import period_map, phase_map, tangent_period_map, with_tangent_method

SCENE = {
    "filament": {"n_beads": 16, "bead_diameter": 0.005, "mubar": 6.0e4},
    "flow": {"kind": "periodic_shear", "shear_rate": 2.0, "sigma": 1.0},
    "integrator": {"method": "ndf", "rtol": 1e-9, "atol": 1e-9},
}


@pytest.fixture(scope="module")
def fmap() -> ShapeMap:
    return ShapeMap(Scene.from_dict(SCENE))


@pytest.fixture
def rng():
    return np.random.default_rng(7)


def _bent(fmap: ShapeMap, rng) -> np.ndarray:
    n = fmap.n_beads
    z = np.concatenate([np.zeros(n - 2), np.ones(n - 1), [1.2]])
    z[: n - 2] += 0.2 * rng.normal(size=n - 2)
    z[n - 2 : -1] += 1e-3 * rng.normal(size=n - 1)
    return z


def test_state_is_the_period_map_bit_for_bit(fmap, rng):
    scene = fmap.scene
    pos = fmap.to_positions(_bent(fmap, rng))
    vectors = rng.normal(size=(3,) + pos.shape) * 1e-2
    out, dout = tangent_period_map(scene, pos, vectors, 2)
    assert out.tobytes() == period_map(scene, pos, 2).tobytes()
    assert dout.shape == vectors.shape and np.all(np.isfinite(dout))
    # phase steps: the history (and the tangents' differences) go on within a period
    out, _ = tangent_period_map(scene, pos, vectors[0], 3, steps_per_period=4, start=1)
    assert out.tobytes() == phase_map(scene, pos, 3, 4, 1).tobytes()
    # the tangent of a block is the block of tangents, and it is linear
    _, one = tangent_period_map(scene, pos, vectors[1], 2)
    np.testing.assert_allclose(dout[1], one, rtol=1e-12, atol=1e-15)
    _, twice = tangent_period_map(scene, pos, 2.0 * vectors[1], 2)
    np.testing.assert_allclose(twice, 2.0 * one, rtol=1e-12, atol=1e-15)


def test_tangent_converges_to_the_flow_derivative(fmap, rng):
    """As the tolerance tightens, the NDF tangent approaches the derivative of the flow map
    (rodas4's tangent at 1e-12, itself checked against differences of its map) at the
    rate the state approaches the flow. Differences of the NDF's own map cannot judge it
    below about 1e-3: a perturbation of 1e-5 already moves the map by its step-control
    decisions (the number of steps to the period end, order changes), which the
    tangent, with steps held fixed, leaves out by design."""
    scene = fmap.scene
    pos = fmap.to_positions(_bent(fmap, rng))
    vec = rng.normal(size=pos.shape)
    vec /= np.abs(vec).max()
    exact_scene = scene.replace(
        {"integrator.method": "rodas4", "integrator.rtol": 1e-12, "integrator.atol": 1e-12}
    )
    _, exact = tangent_period_map(exact_scene, pos, vec, 1)
    size = np.abs(exact).max()
    errors = []
    for tol in (1e-6, 1e-8, 1e-10):
        sc = scene.replace({"integrator.rtol": tol, "integrator.atol": tol})
        _, dout = tangent_period_map(sc, pos, vec, 1)
        errors.append(np.abs(dout - exact).max() / size)
    # the NDF's global error goes like tol^(k/(k+1)), k >= 2: at least 100^(2/3) ~ 20x per
    # hundredfold tolerance for the state, and so for its derivative (10x allowed)
    assert errors[0] > 10 * errors[1] and errors[1] > 10 * errors[2], errors
    assert errors[-1] < 1e-6, errors


def test_shape_map_uses_the_ndf_tangent(fmap, rng):
    """The shape map's Jacobian-vector product is the NDF tangent: central differences
    of the map agree with it to the level of the map's step-control jumps (above)."""
    z = _bent(fmap, rng)
    v = rng.normal(size=z.size)
    tangent = fmap.jvp(z, v)
    eps = 1e-4
    central = fmap.difference(fmap.step(z + eps * v), fmap.step(z - eps * v)) / (2 * eps)
    assert np.linalg.norm(central - tangent) <= 1e-4 * np.linalg.norm(tangent)


def test_newton_on_the_ndf_map_stalls_where_rodas4_converges():
    """Why the orbit search maps with rodas4 (filsim.strobe.with_tangent_method): the
    NDF's map jumps by its step-control decisions at about its tolerance, so Newton on the
    straight fixed point stalls well above the residual that rodas4's smooth map reaches."""
    from filsim.orbits.shooting import periodic_orbit

    scene = Scene.from_dict(SCENE).replace({"integrator.rtol": 1e-10, "integrator.atol": 1e-10})
    results = {}
    for method in ("ndf", "rodas4"):
        fm = ShapeMap(scene.replace({"integrator.method": method}))
        n = fm.n_beads
        z0 = np.concatenate([np.zeros(n - 2), np.ones(n - 1), [np.pi / 2]])
        z0[: n - 2] += 1e-6
        results[method] = periodic_orbit(fm, z0, 1, tol=1e-11, max_iter=6, floquet=0).residual_norm
    assert results["rodas4"] < 1e-11
    assert results["ndf"] > 10 * results["rodas4"], results
    for method in ("ndf", "rodas4", "auto", "cvode"):
        chosen = with_tangent_method(scene.replace({"integrator.method": method}))
        assert chosen.integrator.method == "rodas4"


def test_search_with_ndf_products_converges_on_the_smooth_map(tmp_path):
    """jvp_integrator ndf: the residuals on rodas4's map, the Newton steps' products from
    the NDF's tangent; the search converges as with rodas4's products."""
    from filsim.io import read_dataset
    from filsim.orbits.run_files import cycles_run_to_file
    from filsim.simulate import simulate_to_file

    scene = Scene.from_dict(SCENE).replace({"record.periods": 6, "filament.mubar": 3.35e5})
    run = tmp_path / "run.nc"
    simulate_to_file(scene, run)
    params = {
        "transient": 2, "p_max": 1, "threshold": 10.0, "max_per_period": 1, "max_iter": 8,
        "tol": 1e-9, "rtol": 1e-10, "jvp": "tangent", "floquet": 2, "jvp_rtol": 1e-8,
    }  # fmt: skip
    found = {}
    for integrator in (None, "ndf"):
        out = tmp_path / f"cycles_{integrator}.nc"
        cycles_run_to_file(run, {**params, "jvp_integrator": integrator}, out)
        ds = read_dataset(out)
        assert ds.attrs["integrator.method"] == "rodas4"
        assert bool(ds["success"].values[0]), ds["message"].values[0]
        found[integrator] = float(ds["residual"].values[0])
    assert found["ndf"] <= 1e-9 and found[None] <= 1e-9
    # (the multipliers come from the residual map's products either way; the two
    # searches may land on different orientations of the straight family)
    assert read_dataset(tmp_path / "cycles_ndf.nc").attrs["cycles.param.jvp_integrator"] == "ndf"
