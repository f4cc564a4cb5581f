"""The filament's state over the tracer window (filsim.mixing.state)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from filsim.dynamics.lyapunov import filament_lyapunov
from filsim.mixing import state
from filsim.scene import Scene
from filsim.simulate import simulate

TINY_SCENE = {
    "filament": {"n_beads": 16, "length": 1.28, "bead_diameter": 0.005, "mubar": 6.7e7},
    "flow": {"sigma": 0.75},
    "initial": {"perturbation": {"amplitude": 1.0e-3}},
    "integrator": {"method": "rodas4", "rtol": 1.0e-5, "atol": 1.0e-5},
    "record": {"periods": 40, "observables": []},
}


@pytest.fixture(scope="module")
def trajectory():
    scene = Scene.from_dict(TINY_SCENE)
    return scene, simulate(scene).strobe_positions[10:]


def test_theta_steps_wrap():
    theta = np.array([3.1, -3.1, -3.0, 0.0])
    np.testing.assert_allclose(state.theta_steps(theta), [2 * math.pi - 6.2, 0.1, 3.0])


def test_tangent_growth_matches_two_nearby_trajectories(trajectory):
    # the same exponent by the tangent equations and by Benettin's two trajectories (eps small
    # enough to stay linear, large against the integration error) from the same state
    scene, x = trajectory
    growth = state.tangent_log_growth(scene, x)
    assert growth.shape == (x.shape[0] - 1,)
    two = filament_lyapunov(scene, x[0], n_steps=x.shape[0] - 1, eps=1e-7, n_blocks=3)
    assert growth.mean() == pytest.approx(two.exponent, abs=1e-4)
    # along the stored trajectory each period restarts at the stored state: same growths
    np.testing.assert_allclose(growth, two.log_growth, atol=1e-3)


def test_window_state_blocks_and_shape(trajectory):
    scene, x = trajectory
    ws = state.window_state(scene, x, 10)
    assert ws.block_start.tolist() == [0, 10, 20] and ws.block_stop.tolist() == [10, 20, 30]
    assert ws.theta.shape == (31,) and ws.log_growth.shape == (30,)
    np.testing.assert_allclose(ws.block_lyapunov, ws.log_growth.reshape(3, 10).mean(axis=1))
    np.testing.assert_allclose(ws.block_max_curvature[1], ws.max_curvature[10:21].mean())
    assert np.all(ws.end_to_end > 0) and np.all(ws.end_to_end <= 1.0 + 1e-3)
    skip = state.window_state(scene, x, 10, lyapunov=False)
    assert skip.verdict == "" and np.all(np.isnan(skip.log_growth))
    with pytest.raises(ValueError, match="log_growth"):
        state.window_state(scene, x, 10, log_growth=np.zeros(3))


def test_labels_and_verdict_from_given_growth(trajectory):
    scene, x = trajectory
    rng = np.random.default_rng(0)
    chaotic = 0.8 + 0.3 * rng.normal(size=30)
    ws = state.window_state(scene, x, 10, log_growth=chaotic)
    assert ws.block_label == ["chaotic"] * 3 and ws.verdict == "steady chaotic"
    settling = np.concatenate([chaotic[:20], -0.5 + 0.05 * rng.normal(size=10)])
    ws = state.window_state(scene, x, 10, log_growth=settling)
    assert ws.block_label == ["chaotic", "chaotic", "regular"] and ws.verdict == "transient"
    flat = 0.3 * rng.normal(size=30)
    flat -= flat.reshape(3, 10).mean(axis=1).repeat(10)  # every block's mean exactly 0
    assert state.window_state(scene, x, 10, log_growth=flat).block_label == ["marginal"] * 3
