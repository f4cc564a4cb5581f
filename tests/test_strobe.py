"""Tests of filsim.strobe: the period map as a pure function, and strobe sequences."""

from __future__ import annotations

import numpy as np
import pytest

from filsim import shape
from filsim.initial import initial_positions
from filsim.io import run_to_dataset
from filsim.scene import Scene
from filsim.simulate import simulate
from filsim.strobe import (
    curvature_sequence,
    flat_period_map,
    period_map,
    phase_map,
    remove_rigid_motion,
    theta_sequence,
)

TOL = 1e-9  # integrator rtol = atol for the composition test


@pytest.fixture
def rng():
    return np.random.default_rng(20240611)


def small_scene(**overrides) -> Scene:
    """A 16-bead filament in the straight phase (mubar = 1e3), bent 1 % at t = 0.

    Integrated with rodas4: the composition tests allow a few tolerances between
    two integrations of the same map, which holds for a method whose local
    extrapolation keeps the global error near the tolerance; the NDF (the default,
    auto) grows past it (37-62 tolerances here).
    """
    values = {
        "integrator.method": "rodas4",
        "filament.n_beads": 16,
        "filament.mubar": 1e3,
        "initial.perturbation.amplitude": 1e-2,
        "integrator.rtol": TOL,
        "integrator.atol": TOL,
    }
    values.update(overrides)
    return Scene().replace(values)


def test_period_map_is_pure():
    """Same input, bitwise same output; the input is left alone; no aliasing."""
    scene = small_scene()
    x0 = initial_positions(scene)
    keep = x0.copy()
    first = period_map(scene, x0)
    second = period_map(scene, x0)
    assert np.array_equal(first, second)
    assert np.array_equal(x0, keep)
    assert first is not second and not np.shares_memory(first, second)
    assert not np.allclose(first, x0)  # it did move


def test_period_map_matches_simulate():
    """F^3 is the strobe state at 3T of a run from the same state (same steps, bitwise)."""
    scene = small_scene(**{"record.periods": 3})
    x0 = initial_positions(scene)
    run = simulate(scene, x0)
    assert np.array_equal(period_map(scene, x0, 3), run.strobe_positions[3])


def test_period_map_composes():
    """F^2(x) equals F(F(x)) to the integrator's tolerance, not bitwise.

    ``period_map(x, 2)`` integrates [T, 2T] with the step size carried over
    from the first period (and sin(omega t) at t >= T, equal to its value at
    t - T only to round-off); the composition restarts step control at t = 0.
    Both are solutions within the error control, so they differ by the
    global error. At mubar = 3.35e4 the filament is in the straight phase:
    its bend decays, so errors are damped rather than amplified (unlike the
    buckling regime, docs/model.md), global and local error are alike, and the
    difference in the scaled norm |dx| / (atol + rtol |x|) is O(1). We allow
    5 (scipy's convention); F(x) itself is still 1e3 or more away from F^2(x).
    """
    scene = small_scene(**{"filament.mubar": 3.35e4})
    x0 = initial_positions(scene)
    two = period_map(scene, x0, 2)
    composed = period_map(scene, period_map(scene, x0, 1), 1)
    scaled = np.abs(two - composed) / (TOL + TOL * np.abs(two))
    assert scaled.max() < 5.0
    one = period_map(scene, x0, 1)
    assert (np.abs(two - one) / (TOL + TOL * np.abs(two))).max() > 1e3


def test_period_map_zero_and_bad_counts():
    scene = small_scene()
    x0 = initial_positions(scene)
    same = period_map(scene, x0, 0)
    assert np.array_equal(same, x0) and same is not x0
    with pytest.raises(ValueError, match="n_periods"):
        period_map(scene, x0, -1)
    with pytest.raises(ValueError, match="n_periods"):
        period_map(scene, x0, 1.5)
    with pytest.raises(ValueError, match="positions0"):
        period_map(scene, x0[:-1])


def test_phase_map_is_period_map_in_steps_of_a_period():
    """m = 1: the period map bit for bit; m = 4: four quarter periods make one period
    (to the integrator's tolerance: the step control restarts at every quarter only
    through the landing points, as in a run with 4 samples per period)."""
    scene = small_scene(**{"filament.mubar": 3.35e4})
    x0 = initial_positions(scene)
    assert np.array_equal(phase_map(scene, x0, 2), period_map(scene, x0, 2))
    quarters = phase_map(scene, x0, 4, steps_per_period=4)
    run = simulate(scene.replace({"record.periods": 1, "record.samples_per_period": 4}), x0)
    assert np.array_equal(quarters, run.sample_positions[4])
    # composition over the phase: 1 quarter from phase 0, then 3 from phase 1
    first = phase_map(scene, x0, 1, steps_per_period=4, start=0)
    rest = phase_map(scene, first, 3, steps_per_period=4, start=1)
    scaled = np.abs(rest - quarters) / (TOL + TOL * np.abs(quarters))
    assert scaled.max() < 5.0
    # the phase matters (the flow is not autonomous), and only modulo m
    other = phase_map(scene, first, 3, steps_per_period=4, start=2)
    assert np.abs(other - rest).max() > 1e3 * TOL
    assert np.array_equal(phase_map(scene, first, 3, steps_per_period=4, start=5), rest)


def test_phase_map_bad_arguments():
    scene = small_scene()
    x0 = initial_positions(scene)
    with pytest.raises(ValueError, match="steps_per_period"):
        phase_map(scene, x0, 1, steps_per_period=0)
    with pytest.raises(ValueError, match="n_steps"):
        phase_map(scene, x0, -1)
    with pytest.raises(TypeError):
        phase_map(scene, x0, 1.5)
    with pytest.raises(ValueError, match="shape"):
        phase_map(scene, x0[:-1], 1)
    assert np.array_equal(phase_map(scene, x0, 0, 3), x0)


def test_flat_period_map():
    scene = small_scene()
    x0 = initial_positions(scene)
    step = flat_period_map(scene)
    out = step(x0.ravel())
    assert out.shape == (x0.size,)
    assert np.array_equal(out, period_map(scene, x0).ravel())


def _rigid_modes(ref):
    """Unit translations and infinitesimal rotations about the centroid, (k, N, dim)."""
    n, dim = ref.shape
    r = ref - ref.mean(axis=0)
    modes = [np.tile(np.eye(dim)[c], (n, 1)) for c in range(dim)]
    if dim == 2:
        modes.append(np.stack([-r[:, 1], r[:, 0]], axis=1))
    else:
        modes.extend(np.cross(np.eye(3)[c], r) for c in range(3))
    return np.array(modes)


@pytest.mark.parametrize("dim", [2, 3])
def test_remove_rigid_motion(rng, dim):
    """Rigid motions are removed exactly; the rest is orthogonal to them; a projection."""
    ref = rng.normal(size=(12, dim))
    modes = _rigid_modes(ref)
    rigid = np.tensordot(rng.normal(size=modes.shape[0]), modes, axes=1)
    assert np.abs(remove_rigid_motion(rigid, ref)).max() < 1e-12
    delta = rng.normal(size=ref.shape)
    out = remove_rigid_motion(delta, ref)
    assert np.abs(np.tensordot(modes, out, axes=([1, 2], [0, 1]))).max() < 1e-12
    assert np.allclose(remove_rigid_motion(out, ref), out, atol=1e-13)
    # adding a rigid motion to delta changes nothing
    assert np.allclose(remove_rigid_motion(delta + rigid, ref), out, atol=1e-12)


def test_remove_rigid_motion_straight_3d(rng):
    """A straight 3-D filament has no rotation about its own axis: still a clean projection."""
    ref = np.zeros((10, 3))
    ref[:, 2] = np.linspace(0.0, 1.0, 10)
    delta = rng.normal(size=ref.shape)
    out = remove_rigid_motion(delta, ref)
    assert np.all(np.isfinite(out))
    assert np.abs(out.sum(axis=0)).max() < 1e-12
    assert np.allclose(remove_rigid_motion(out, ref), out, atol=1e-13)
    with pytest.raises(ValueError, match="delta"):
        remove_rigid_motion(delta[:, :2], ref)


def test_theta_and_curvature_sequences():
    """From a RunResult, from a Dataset's variables, and from its positions alone."""
    scene = small_scene(**{"record.periods": 3})
    run = simulate(scene)
    ds = run_to_dataset(run)
    rest = scene.derived().rest_length
    expect_theta = shape.theta(run.strobe_positions)
    expect_kappa = shape.curvature(run.strobe_positions, rest)
    assert theta_sequence(run).shape == (4,)
    assert np.array_equal(theta_sequence(run), expect_theta)
    assert np.array_equal(theta_sequence(ds), ds["theta"].values)
    assert np.array_equal(curvature_sequence(run), expect_kappa)
    assert np.array_equal(curvature_sequence(ds), ds["curvature"].values)
    bare = ds.drop_vars(["theta", "curvature"])
    assert np.allclose(theta_sequence(bare), expect_theta, rtol=0, atol=1e-15)
    assert np.allclose(curvature_sequence(bare), expect_kappa, rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="run"):
        theta_sequence(bare.drop_vars("position"))
