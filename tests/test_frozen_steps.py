"""The NDF's map with its steps frozen (filsim.frozen_steps, filsim.integrate.ndf_replay.replay):
recorded, it is the adaptive map to the bit; replayed, it is smooth, its tangent is its
exact derivative, and Newton on it converges to round-off where the adaptive map stalls."""

from __future__ import annotations

import numpy as np
import pytest

from filsim.frozen_steps import ScheduleBook, record_phase_map, replay_phase_map
from filsim.orbits.maps import ShapeMap
from filsim.scene import Scene
from filsim.simulate import SimulationError
from filsim.strobe import phase_map

SCENE = {
    "filament": {"n_beads": 16, "bead_diameter": 0.005, "mubar": 6.0e4},
    "flow": {"kind": "periodic_shear", "shear_rate": 2.0, "sigma": 1.0},
    "integrator": {"method": "ndf", "rtol": 1e-9, "atol": 1e-9},
}


@pytest.fixture(scope="module")
def scene() -> Scene:
    return Scene.from_dict(SCENE)


@pytest.fixture
def rng():
    return np.random.default_rng(11)


def _bent_positions(scene, rng) -> np.ndarray:
    fmap = ShapeMap(scene)
    n = fmap.n_beads
    z = np.concatenate([np.zeros(n - 2), np.ones(n - 1), [1.2]])
    z[: n - 2] += 0.2 * rng.normal(size=n - 2)
    z[n - 2 : -1] += 1e-3 * rng.normal(size=n - 1)
    return fmap.to_positions(z)


def test_recording_is_the_adaptive_map_bit_for_bit(scene, rng):
    pos = _bent_positions(scene, rng)
    out, schedules = record_phase_map(scene, pos, 1)
    assert out.tobytes() == phase_map(scene, pos, 1).tobytes()
    assert len(schedules) == 1 and schedules[0].shape[1] == 2
    # steps are positive and add up to the period, orders are 1..5
    steps, orders = schedules[0][:, 0], schedules[0][:, 1]
    assert np.all(steps > 0) and np.all((orders >= 1) & (orders <= 5))
    np.testing.assert_allclose(steps.sum(), scene.derived().period, rtol=1e-12)
    # phase steps: the history goes on within a period, one schedule per call
    out, schedules = record_phase_map(scene, pos, 3, steps_per_period=4, start=1)
    assert out.tobytes() == phase_map(scene, pos, 3, 4, 1).tobytes()
    assert len(schedules) == 3


def test_replay_at_its_state_is_the_recorded_map_to_the_newton_tolerance(scene, rng):
    pos = _bent_positions(scene, rng)
    out, schedules = record_phase_map(scene, pos, 3, steps_per_period=4, start=1)
    again = replay_phase_map(scene, pos, schedules, steps_per_period=4, start=1)
    # the adaptive Newton stops at a fraction of the tolerance (1e-9 here), the replay's
    # at round-off; a period of this non-chaotic state does not amplify the difference
    assert np.abs(again - out).max() < 10 * scene.integrator.rtol
    assert again.tobytes() == replay_phase_map(scene, pos, schedules, 4, 1).tobytes()


def test_tangent_is_the_derivative_of_the_replayed_map(scene, rng):
    """Forward differences of the replayed map approach its tangent as O(eps) and central
    differences as O(eps^2), until round-off: the map is smooth and the tangent exact
    (the adaptive map's differences stop at about 1e-3, tests/test_ndf_tangent.py)."""
    pos = _bent_positions(scene, rng)
    _, schedules = record_phase_map(scene, pos, 1)
    vec = rng.normal(size=pos.shape)
    vec /= np.abs(vec).max()
    base, tangent = replay_phase_map(scene, pos, schedules, tangents=vec)
    size = np.abs(tangent).max()
    forward, central = [], []
    for eps in (1e-2, 1e-3, 1e-4):
        plus = replay_phase_map(scene, pos + eps * vec, schedules)
        minus = replay_phase_map(scene, pos - eps * vec, schedules)
        forward.append(np.abs((plus - base) / eps - tangent).max() / size)
        central.append(np.abs((plus - minus) / (2 * eps) - tangent).max() / size)
    for k in range(2):
        assert 5 < forward[k] / forward[k + 1] < 20, forward
        assert 50 < central[k] / central[k + 1] < 200, central
    assert central[-1] < 1e-6, central
    # a block of tangents is the tangents one by one, with the state unchanged
    block = np.stack([vec, rng.normal(size=pos.shape)])
    out, dblock = replay_phase_map(scene, pos, schedules, tangents=block)
    assert out.tobytes() == base.tobytes()
    np.testing.assert_allclose(dblock[0], tangent, rtol=1e-12, atol=1e-15)


def test_newton_on_the_frozen_map_converges_to_round_off(scene, rng):
    """Solve P(z) - z = P(z_true) - z_true (the orbit equation, shifted so that a bent
    state solves it; P's strongly damped modes make P itself nearly singular) from a
    perturbed z_true with the dense Jacobian of the frozen map: the residual falls
    quadratically to round-off, with one recording (the start is the anchor)."""
    scene = scene.replace({"integrator.rtol": 1e-10, "integrator.atol": 1e-10})
    fmap = ShapeMap(scene, frozen_steps=True)
    z_true = fmap.from_positions(_bent_positions(scene, rng))
    z = z_true + 1e-4 * rng.normal(size=z_true.size)
    shift = fmap.difference(fmap.step(z_true), z_true)
    norms = []
    for _ in range(4):
        residual = fmap.difference(fmap.step(z), z) - shift
        norms.append(np.linalg.norm(residual) / np.linalg.norm(z))
        z = z - np.linalg.solve(fmap.jacobian(z) - np.eye(z.size), residual)
    assert norms[1] < 1e-3 * norms[0] and norms[2] < 1e-13, norms  # quadratic, then round-off
    assert fmap.book.n_recorded == 1


def test_shape_map_with_frozen_steps_has_no_jump_at_its_anchor(scene, rng):
    fmap = ShapeMap(scene, frozen_steps=True)
    z = fmap.from_positions(_bent_positions(scene, rng))
    v = rng.normal(size=z.size)
    first = fmap.step(z)  # records z as the anchor, returns the replay
    assert fmap.book.n_recorded == 1
    assert fmap.step(z).tobytes() == first.tobytes()
    tangent = fmap.jvp(z, v)
    for eps in (1e-6, 1e-7):
        moved = fmap.step(z + eps * v)
        assert np.linalg.norm(moved - first - eps * tangent) < 1e-3 * eps * np.linalg.norm(tangent)
    assert fmap.book.n_recorded == 1 and fmap.book.n_replayed == 4
    # far from every anchor: recorded afresh; a new map at another tolerance has its own book
    fmap.step(z + 0.5 * v / np.linalg.norm(v) * np.linalg.norm(z))
    assert fmap.book.n_recorded == 2
    assert fmap.with_rtol(1e-8).book.n_recorded == 0


def test_schedule_book_takes_the_nearest_anchor_within_its_radius():
    book = ScheduleBook(radius=0.1)
    a, b = np.array([1.0, 0.0]), np.array([1.05, 0.0])
    book.add("k", a, ["a"])
    book.add("k", b, ["b"])
    assert book.find("k", np.array([1.04, 0.0])) == ["b"]
    assert book.find("k", np.array([0.99, 0.0])) == ["a"]
    assert book.find("k", np.array([2.0, 0.0])) is None
    assert book.find("other", a) is None
    book.clear()
    assert book.find("k", a) is None


def test_bad_inputs(scene, rng):
    pos = _bent_positions(scene, rng)
    with pytest.raises(ValueError, match="NDF"):
        record_phase_map(scene.replace({"integrator.method": "rodas4"}), pos, 1)
    with pytest.raises(ValueError, match="NDF"):
        ShapeMap(scene.replace({"integrator.method": "rodas4"}), frozen_steps=True)
    with pytest.raises(ValueError, match="shape"):
        record_phase_map(scene, pos[:-1], 1)
    with pytest.raises(ValueError, match="non-finite"):
        record_phase_map(scene, np.full_like(pos, np.nan), 1)
    # a schedule replayed from a state it cannot carry (steps 1000x too long): Newton fails
    _, schedules = record_phase_map(scene, pos, 1)
    long_steps = [np.column_stack([s[:, 0] * 1e3, s[:, 1]]) for s in schedules]
    with pytest.raises(SimulationError):
        replay_phase_map(scene.replace({"filament.mubar": 6.0e7}), pos, long_steps)


def test_search_on_the_frozen_ndf_map(tmp_path):
    """map_integrator ndf: residuals, products and multipliers on the frozen NDF map. On a
    buckled period-1 orbit (N = 32, sigma 0.75, mubar 3.35e5) it converges as the rodas4
    map does, with the same multipliers to ARPACK's tolerance (1e-6) plus the two maps'
    discretisation difference at rtol 1e-10."""
    from filsim.io import read_dataset
    from filsim.orbits.run_files import cycles_run_to_file
    from filsim.simulate import simulate_to_file

    scene = Scene.from_dict(SCENE).replace(
        {
            "filament.n_beads": 32,
            "filament.mubar": 3.35e5,
            "flow.sigma": 0.75,
            "initial.perturbation.amplitude": 1e-2,
            "integrator.rtol": 1e-8,
            "integrator.atol": 1e-8,
            "record.periods": 40,
        }
    )
    run = tmp_path / "run.nc"
    simulate_to_file(scene, run)
    params = {
        "transient": 35, "p_max": 1, "threshold": 10.0, "max_per_period": 1, "max_iter": 10,
        "tol": 1e-9, "rtol": 1e-10, "jvp": "tangent", "floquet": 2,
    }  # fmt: skip
    found = {}
    for integrator in ("ndf", None):
        out = tmp_path / f"cycles_{integrator}.nc"
        given = {**params, "map_integrator": integrator} if integrator else params
        cycles_run_to_file(run, given, out)
        ds = read_dataset(out)
        assert ds.attrs["integrator.method"] == (integrator or "rodas4")
        assert bool(ds["success"].values[0]), ds["message"].values[0]
        assert float(ds["residual"].values[0]) <= 1e-9
        found[integrator] = ds["floquet_real"].values[0]
    assert read_dataset(tmp_path / "cycles_ndf.nc").attrs["cycles.param.map_integrator"] == "ndf"
    np.testing.assert_allclose(found["ndf"], found[None], rtol=1e-5)
    assert 0.9 < found["ndf"][0] < 1.0  # a stable orbit, the slow mode of the buckled shape
    # the multipliers from a tighter map of their own
    out = tmp_path / "cycles_floquet.nc"
    cycles_run_to_file(run, {**params, "map_integrator": "ndf", "floquet_rtol": 1e-12}, out)
    ds = read_dataset(out)
    assert ds.attrs["cycles.param.floquet_rtol"] == 1e-12
    np.testing.assert_allclose(ds["floquet_real"].values[0], found[None], rtol=1e-5)
    with pytest.raises(ValueError, match="map_integrator"):
        cycles_run_to_file(run, {**params, "map_integrator": "rodas4"}, tmp_path / "x.nc")
    # rodas4's map as the fallback: it takes the frozen NDF's map
    with pytest.raises(ValueError, match="fallback_iter"):
        cycles_run_to_file(run, {**params, "fallback_iter": 2}, tmp_path / "x.nc")
    with pytest.raises(ValueError, match="jvp_integrator"):
        cycles_run_to_file(
            run, {**params, "map_integrator": "ndf", "jvp_integrator": "ndf"}, tmp_path / "x.nc"
        )


def test_segment_maps_keep_one_schedule_per_segment(scene, rng):
    """Multiple shooting gives each segment its own frozen map (own book, wide radius), so
    two segments at nearby states do not share a schedule, and the plain map is shared."""
    fmap = ShapeMap(scene, frozen_steps=True)
    maps = fmap.segment_maps(3)
    assert len({id(m.book) for m in maps}) == 3 and id(fmap.book) not in {id(m.book) for m in maps}
    assert all(m.anchor_radius > fmap.anchor_radius for m in maps)
    z = fmap.from_positions(_bent_positions(scene, rng))
    near = z + 1e-3 * rng.normal(size=z.size)
    maps[0].step(z)
    maps[1].step(near)
    assert maps[0].book.n_recorded == maps[1].book.n_recorded == 1
    # a trial state far from the first (0.1 relative) still replays that first schedule
    far = z * 1.1
    maps[0].step(far)
    assert maps[0].book.n_recorded == 1 and maps[0].book.n_replayed == 1
    plain = ShapeMap(scene)
    assert plain.segment_maps(2) == [plain, plain]


def test_with_products_takes_its_values_from_one_map_and_its_products_from_the_other(rng):
    """WithProducts: step, difference and layout of the residual map (rodas4), products
    and dense Jacobians of the product map (the NDF); tolerances, steps per period and
    segment maps change both alike."""
    from filsim.orbits.maps import WithProducts

    rodas = Scene.from_dict(SCENE).replace(
        {"integrator.method": "rodas4", "integrator.rtol": 1e-10, "integrator.atol": 1e-10}
    )
    residual_map, product_map = (
        ShapeMap(rodas),
        ShapeMap(rodas.replace({"integrator.method": "ndf"})),
    )
    both = WithProducts(residual_map, product_map)
    z = residual_map.from_positions(_bent_positions(residual_map.scene, rng))
    v = rng.normal(size=z.size)
    np.testing.assert_array_equal(both.step(z), residual_map.step(z))
    np.testing.assert_array_equal(both.jvp(z, v), product_map.jvp(z, v))
    assert both.size == residual_map.size and both.has_jvp
    np.testing.assert_array_equal(both.normalize(z + 7.0), residual_map.normalize(z + 7.0))
    # the two tangents agree to the NDF's accuracy at 1e-10 (tests/test_ndf_tangent.py)
    exact = residual_map.jvp(z, v)
    assert np.linalg.norm(both.jvp(z, v) - exact) <= 1e-5 * np.linalg.norm(exact)
    tight = both.with_rtol(1e-11).with_steps_per_period(2)
    assert tight.residual_map.scene.integrator.rtol == tight.product_map.scene.integrator.rtol
    assert tight.residual_map.steps_per_period == tight.product_map.steps_per_period == 2
    assert all(isinstance(m, WithProducts) for m in both.segment_maps(3))
    with pytest.raises(AttributeError):
        both.no_such_attribute  # noqa: B018
