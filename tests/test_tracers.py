"""Tests of filsim.tracers: RPY tracer velocity, coupled advection, seeding, mixing statistics.

The advection tests use a short, stiff filament (N = 10, L = 0.05 so that the
bond a = 5.6e-3 just exceeds d = 5e-3, mubar = 1e4) bent into a half sine wave:
its elastic forces are large enough that the flow it induces moves tracers a
few millimetres a quarter period, about a fifth of the background shear.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from filsim.initial import initial_positions
from filsim.integrate import METHODS, N_COUNTERS
from filsim.mixing import advection, statistics, tails, velocity
from filsim.model.forces import elastic_forces
from filsim.model.rhs import rhs
from filsim.scene import Scene

VISCOSITY = 10.0
DIAMETER = 0.005


def small_scene(dim=2, mubar=1e4, **flow):
    return Scene.from_dict(
        {
            "filament": {"n_beads": 10, "length": 0.05, "mubar": mubar, "dim": dim},
            "flow": {"kind": "periodic_shear", "shear_rate": 2.0, "sigma": 1.0, **flow},
            "initial": {
                "perturbation": {
                    "mode": 1,
                    "amplitude": 0.1,
                    "out_of_plane": 0.05 if dim == 3 else 0.0,
                }
            },
        }
    )


def forces_of(scene, positions):
    fp, _ = scene.packed()
    out = np.empty(positions.size)
    elastic_forces(positions.ravel().copy(), *positions.shape, fp[1], fp[2], fp[3], out)
    return out.reshape(positions.shape)


def rpy_numpy(points, beads, forces, eta, d):
    """Plain double loop: U = sum_i G(r - R_i) F_i with the paper's G (const inside a bead)."""
    beads3 = np.zeros((beads.shape[0], 3))
    forces3 = np.zeros((beads.shape[0], 3))
    beads3[:, : beads.shape[1]] = beads
    forces3[:, : beads.shape[1]] = forces
    out = np.zeros((points.shape[0], 3))
    eye = np.eye(3)
    for k, p in enumerate(points):
        for b, f in zip(beads3, forces3, strict=True):
            vec = p - b
            r = np.linalg.norm(vec)
            if r >= d / 2:
                rr = np.outer(vec, vec) / r**2
                g = (eye + rr + d**2 / (4 * r**2) * (eye / 3 - rr)) / (8 * np.pi * eta * r)
            else:
                g = eye / (3 * np.pi * eta * d)
            out[k] += g @ f
    return out


def chain(rng, n_beads, dim, spacing=0.006):
    """A random, gently bent chain of beads (N, dim)."""
    steps = rng.normal(size=(n_beads - 1, dim)) * 0.3
    steps[:, 1] += 1.0
    steps *= spacing / np.linalg.norm(steps, axis=1, keepdims=True)
    return np.vstack([np.zeros(dim), np.cumsum(steps, axis=0)])


def points_away(rng, beads, n, min_dist, box=0.04):
    beads3 = np.zeros((beads.shape[0], 3))
    beads3[:, : beads.shape[1]] = beads
    centre = beads3.mean(axis=0)
    out = []
    while len(out) < n:
        p = centre + rng.uniform(-box, box, 3)
        if np.min(np.linalg.norm(beads3 - p, axis=1)) > min_dist:
            out.append(p)
    return np.array(out)


# --------------------------------------------------------------------------
# velocity kernel
# --------------------------------------------------------------------------


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("parallel", [True, False])
def test_kernel_matches_plain_numpy(dim, parallel):
    rng = np.random.default_rng(11 + dim)
    beads = chain(rng, 12, dim)
    forces = rng.normal(size=beads.shape)
    points = np.vstack(
        [
            points_away(rng, beads, 20, 0.0),
            np.append(beads[3], [0.0] * (3 - dim)) + [0.001, -0.0005, 0.0007],  # inside bead 3
        ]
    )
    gdot = 0.7
    got, n_close = velocity.tracer_velocity(
        points, beads, forces, VISCOSITY, DIAMETER, gdot, parallel=parallel
    )
    want = rpy_numpy(points, beads, forces, VISCOSITY, DIAMETER)
    want[:, 0] += gdot * points[:, 1]
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-14 * np.abs(want).max())
    assert n_close >= 1


def test_parallel_and_serial_kernels_agree():
    rng = np.random.default_rng(5)
    beads = chain(rng, 64, 3)
    forces = rng.normal(size=beads.shape)
    points = points_away(rng, beads, 300, 0.0)
    a, na = velocity.tracer_velocity(points, beads, forces, VISCOSITY, DIAMETER, 0.3, parallel=True)
    b, nb = velocity.tracer_velocity(
        points, beads, forces, VISCOSITY, DIAMETER, 0.3, parallel=False
    )
    np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-16)
    assert na == nb


def test_far_field_tends_to_stokeslet_as_d2_over_r2():
    rng = np.random.default_rng(2)
    force = rng.normal(size=(1, 3))
    bead = np.zeros((1, 3))
    devs = []
    for r in [3 * DIAMETER, 10 * DIAMETER, 100 * DIAMETER, 1000 * DIAMETER]:
        direction = rng.normal(size=3)
        vec = r * direction / np.linalg.norm(direction)
        u, _ = velocity.tracer_velocity(vec[None, :], bead, force, VISCOSITY, DIAMETER)
        rr = np.outer(vec, vec) / r**2
        stokeslet = (np.eye(3) + rr) @ force[0] / (8 * np.pi * VISCOSITY * r)
        dev = np.linalg.norm(u[0] - stokeslet) / np.linalg.norm(stokeslet)
        devs.append(dev)
        # |(I/3 - RR) F| / |(I + RR) F| = 1/3 for any F, so the deviation is d^2 / (12 R^2)
        assert dev * 12 * r**2 / DIAMETER**2 == pytest.approx(1.0, rel=1e-6)
    assert devs[-1] < 1e-7 and np.all(np.diff(devs) < 0)


def test_induced_velocity_is_divergence_free():
    rng = np.random.default_rng(7)
    beads = chain(rng, 16, 3)
    forces = rng.normal(size=beads.shape)
    points = points_away(rng, beads, 25, 3 * DIAMETER, box=0.03)
    h = 1e-6
    grads = np.empty((points.shape[0], 3, 3))
    for c in range(3):
        step = np.zeros(3)
        step[c] = h
        up, _ = velocity.tracer_velocity(points + step, beads, forces, VISCOSITY, DIAMETER)
        dn, _ = velocity.tracer_velocity(points - step, beads, forces, VISCOSITY, DIAMETER)
        grads[:, :, c] = (up - dn) / (2 * h)
    div = np.trace(grads, axis1=1, axis2=2)
    size = np.linalg.norm(grads, axis=(1, 2))
    assert np.all(size > 0)
    assert np.max(np.abs(div) / size) < 1e-6


def test_close_encounter_inside_a_bead_is_counted_and_regular():
    bead = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])
    force = np.array([[0.3, -0.2, 0.5], [0.0, 0.0, 0.0]])
    radius = DIAMETER / 2
    inside = np.array([[0.2 * radius, 0.3 * radius, -0.1 * radius]])
    counts = np.zeros(1, dtype=np.int64)
    u, n_close = velocity.tracer_velocity(
        inside, bead, force, VISCOSITY, DIAMETER, close_counts=counts
    )
    assert n_close == 1 and counts[0] == 1
    np.testing.assert_allclose(u[0], force[0] / (3 * np.pi * VISCOSITY * DIAMETER), rtol=1e-13)
    velocity.tracer_velocity(inside, bead, force, VISCOSITY, DIAMETER, close_counts=counts)
    assert counts[0] == 2  # accumulates
    # continuous at the bead surface: just outside -> just inside
    direction = np.array([0.6, 0.0, 0.8])
    out_u, n_out = velocity.tracer_velocity(
        ((1 + 1e-9) * radius * direction)[None], bead, force, VISCOSITY, DIAMETER
    )
    in_u, n_in = velocity.tracer_velocity(
        ((1 - 1e-9) * radius * direction)[None], bead, force, VISCOSITY, DIAMETER
    )
    assert (n_out, n_in) == (0, 1)
    np.testing.assert_allclose(out_u, in_u, rtol=1e-7)


def test_velocity_field_uses_scene_forces_and_shear():
    scene = small_scene()
    fil = initial_positions(scene)
    rng = np.random.default_rng(3)
    points = points_away(rng, fil, 6, 2 * DIAMETER)
    t = 0.4
    got, _ = velocity.velocity_field(scene, fil, points, t)
    gdot = 2.0 * math.sin(2.0 * t)
    want = rpy_numpy(points, fil, forces_of(scene, fil), VISCOSITY, DIAMETER)
    want[:, 0] += gdot * points[:, 1]
    np.testing.assert_allclose(got, want, rtol=1e-11, atol=1e-14)


# --------------------------------------------------------------------------
# advection
# --------------------------------------------------------------------------


def test_dormand_prince_tableau():
    a, c = advection.DP_MATRIX, advection.DP_NODES
    np.testing.assert_allclose(a.sum(axis=1), c, atol=1e-15)
    np.testing.assert_allclose(advection.DP_WEIGHTS_5[:6], a[6], atol=0)
    assert np.all(np.diff(c) >= 0)  # monotone nodes: the filament only moves forward
    for b, order in ((advection.DP_WEIGHTS_5, 5), (advection.DP_WEIGHTS_4, 4)):
        for q in range(order):  # quadrature conditions sum b c^q = 1/(q+1)
            assert np.dot(b, c**q) == pytest.approx(1.0 / (q + 1), abs=1e-14)
    b = advection.DP_WEIGHTS_5[:6]
    a6 = a[:6, :6]
    c6 = c[:6]
    assert b @ a6 @ c6 == pytest.approx(1 / 6, abs=1e-14)
    assert b @ (c6 * (a6 @ c6)) == pytest.approx(1 / 8, abs=1e-14)
    assert b @ a6 @ a6 @ c6 == pytest.approx(1 / 24, abs=1e-14)


def test_background_flow_only_follows_exact_shear():
    scene = small_scene()
    fil = initial_positions(scene)
    rng = np.random.default_rng(4)
    x0 = rng.uniform(-0.05, 0.05, size=(7, 3))
    period = scene.derived().period
    times = np.linspace(0.0, 3 * period, 13)
    res = advection.advect(
        scene, fil, x0, 0.0, times[-1], rtol=1e-10, atol=1e-13,
        sample_times=times, include_filament=False,
    )  # fmt: skip
    np.testing.assert_array_equal(res.times, times)
    shear, omega = 2.0, 2.0
    want = np.repeat(x0[None], times.size, axis=0)
    want[:, :, 0] += x0[None, :, 1] * (shear * (1 - np.cos(omega * times)) / omega)[:, None]
    np.testing.assert_allclose(res.tracer_positions, want, rtol=0, atol=1e-10)
    assert res.counters["n_pairs"] == 0
    assert np.all(res.close_encounters == 0)


def _coupled_reference(scene, fil0, x0, t1, frozen=False):
    fp, ip = scene.packed()
    n_f = fil0.size
    n_beads, dim = fil0.shape

    def f(t, state):
        fil = state[:n_f].copy()
        pts = state[n_f:].reshape(-1, 3)
        dfil = np.empty(n_f)
        rhs(t, fil, fp, ip, dfil)
        if frozen:
            dfil[:] = 0.0
        u, _ = velocity.velocity_field(scene, fil.reshape(n_beads, dim), pts, t)
        return np.concatenate([dfil, u.ravel()])

    sol = solve_ivp(
        f, (0.0, t1), np.concatenate([fil0.ravel(), x0.ravel()]), method="Radau",
        rtol=1e-11, atol=1e-14,
    )  # fmt: skip
    assert sol.success
    return sol.y[n_f:, -1].reshape(-1, 3), sol.y[:n_f, -1].reshape(n_beads, dim)


@pytest.mark.parametrize("dim", [2, 3])
def test_advect_matches_coupled_reference_not_frozen_filament(dim):
    scene = small_scene(dim=dim)
    fil0 = initial_positions(scene)
    centre = advection.filament_midpoint(fil0)
    x0, _ = advection.seed_rings(
        centre, n_rings=2, per_ring=3, r_min=0.006, r_max=0.015, offset=0.004
    )
    t1 = 0.25 * scene.derived().period
    res = advection.advect(
        scene, fil0, x0, 0.0, t1, rtol=1e-10, atol=1e-13,
        filament_rtol=1e-10, filament_atol=1e-13,
    )  # fmt: skip
    ref, ref_fil = _coupled_reference(scene, fil0, x0, t1)
    frozen, _ = _coupled_reference(scene, fil0, x0, t1, frozen=True)
    bg = advection.advect(scene, fil0, x0, 0.0, t1, rtol=1e-10, atol=1e-13, include_filament=False)
    err = np.abs(res.tracer_positions[-1] - ref).max()
    induced = np.abs(ref - bg.tracer_positions[-1]).max()
    frozen_err = np.abs(frozen - ref).max()
    assert induced > 1e-3  # the filament's flow matters here
    assert frozen_err > 1e-4  # and so does its motion
    assert err < 1e-8
    np.testing.assert_allclose(res.filament_positions[-1], ref_fil, atol=1e-9)
    assert res.counters["n_steps"] > 0 and res.counters["filament_n_steps"] > 0


def test_advect_filament_matches_direct_integration():
    scene = small_scene()
    fil0 = initial_positions(scene)
    x0 = advection.seed_rings(advection.filament_midpoint(fil0), 1, 4, 0.01, 0.01, 0.004)[0]
    period = scene.derived().period
    times = np.linspace(0, period, 5)
    res = advection.advect(
        scene, fil0, x0, 0.0, period, rtol=1e-8, atol=1e-11, sample_times=times,
        filament_rtol=1e-10, filament_atol=1e-13,
    )  # fmt: skip
    fp, ip = scene.packed()
    y = fil0.ravel().copy()
    counters = np.zeros(N_COUNTERS, dtype=np.int64)
    for k in range(1, times.size):
        status, _, _ = METHODS["rodas4"].advance(
            y, times[k - 1], times[k], 0.0, 1e-10, 1e-13, fp, ip, 10**6, counters
        )
        assert status == 0
        np.testing.assert_allclose(res.filament_positions[k].ravel(), y, atol=1e-9)


def test_flow_map_preserves_volume():
    scene = small_scene(dim=3)
    fil0 = initial_positions(scene)
    centre = advection.filament_midpoint(fil0)
    rng = np.random.default_rng(8)
    bases = centre + rng.uniform(-0.012, 0.012, size=(3, 3))
    bases[:, 2] = centre[2] + np.array([0.004, -0.005, 0.006])
    eps = 5e-6  # central differences: det error ~ (eps/0.01)^2 ~ 1e-8
    offsets = np.vstack([eps * np.eye(3), -eps * np.eye(3)])
    # one advection for all stencil points, so they share steps and filament states
    x0 = (bases[:, None, :] + offsets[None, :, :]).reshape(-1, 3)
    t1 = 0.2 * scene.derived().period
    res = advection.advect(scene, fil0, x0, 0.0, t1, rtol=1e-11, atol=1e-14)
    bg = advection.advect(scene, fil0, x0, 0.0, t1, rtol=1e-11, atol=1e-14, include_filament=False)
    for xs, xs_bg in (
        (res.tracer_positions[-1].reshape(3, 6, 3), bg.tracer_positions[-1].reshape(3, 6, 3)),
    ):
        for m in range(3):
            jac = ((xs[m, :3] - xs[m, 3:]) / (2 * eps)).T
            jac_bg = ((xs_bg[m, :3] - xs_bg[m, 3:]) / (2 * eps)).T
            assert np.linalg.det(jac_bg) == pytest.approx(1.0, abs=1e-8)
            assert np.abs(jac - jac_bg).max() > 1e-2  # the filament deforms the map
            assert np.linalg.det(jac) == pytest.approx(1.0, abs=1e-7)


def test_advect_counts_close_encounters():
    scene = small_scene()
    fil0 = initial_positions(scene)
    x0 = np.array(
        [
            [fil0[4, 0] + 0.0003, fil0[4, 1], 0.0002],  # inside bead 4
            [fil0[4, 0] + 0.02, fil0[4, 1], 0.01],  # far
        ]
    )
    res = advection.advect(scene, fil0, x0, 0.0, 0.05, rtol=1e-7, atol=1e-10)
    assert res.close_encounters[0] > 0
    assert res.close_encounters[1] == 0


def test_control_error_ranks_and_norms():
    errors = np.array([0.1, 3.0, 0.5, 7.0, 0.2])
    assert advection.control_error(errors) == 7.0
    assert advection.control_error(errors, n_allowed=1) == 3.0
    assert advection.control_error(errors, n_allowed=2) == 0.5
    assert advection.control_error(errors, n_allowed=99) == 0.1
    assert advection.control_error(errors, "rms") == pytest.approx(np.sqrt(np.mean(errors**2)))
    assert advection.control_error(np.array([0.1, np.nan])) == math.inf
    assert advection.control_error(np.empty(0)) == 0.0


def _close_and_far(scene, fil0):
    """64 tracers well away from the filament and one inside bead 1, near its surface."""
    centre = advection.filament_midpoint(fil0)
    far, _ = advection.seed_rings(centre, 4, 16, 0.01, 0.03, 0.01)
    close = np.array([[fil0[1, 0], fil0[1, 1], 0.2 * DIAMETER]])
    return far, close


def test_substepping_keeps_one_close_tracer_from_setting_everyones_step():
    scene = small_scene()
    fil0 = initial_positions(scene)
    far, close = _close_and_far(scene, fil0)
    t1 = 0.5 * scene.derived().period
    tol = dict(rtol=1e-9, atol=1e-11, filament_rtol=1e-12, filament_atol=1e-15)

    def run(points, fraction=0.0):
        return advection.advect(scene, fil0, points, 0.0, t1, substep_fraction=fraction, **tol)

    alone_far = run(far).counters
    alone_close = run(close).counters
    # the close tracer alone needs far more steps than the others (else the test says nothing)
    assert alone_close["n_steps"] > 1.6 * alone_far["n_steps"]
    both = np.vstack([far, close])
    plain = run(both).counters
    sub = run(both, 0.02).counters  # floor(0.02 * 65) = 1 tracer may be sub-stepped
    # without sub-stepping the one close tracer sets the step of all 65
    assert plain["n_steps"] >= 0.9 * alone_close["n_steps"]
    assert plain["n_substeps"] == 0
    # with it, all 65 step like the far ones and the close one takes its own steps
    assert sub["n_steps"] <= 1.1 * alone_far["n_steps"]
    assert sub["n_rejected"] <= alone_far["n_rejected"] + 2
    assert sub["n_substeps"] >= 0.8 * alone_close["n_steps"]
    assert sub["n_substepped"] > 0
    assert sub["n_pairs"] < 0.5 * plain["n_pairs"]


@pytest.mark.parametrize("fraction", [0.0, 0.02])
def test_advect_error_follows_the_tolerance_with_and_without_substeps(fraction):
    scene = small_scene()
    fil0 = initial_positions(scene)
    far, close = _close_and_far(scene, fil0)
    points = np.vstack([far, close])
    t1 = 0.5 * scene.derived().period
    fil_tol = dict(filament_rtol=1e-12, filament_atol=1e-15)
    ref = advection.advect(scene, fil0, points, 0.0, t1, rtol=1e-13, atol=1e-16, **fil_tol)
    errors = {}
    for rtol in (1e-6, 1e-8):
        atol = 1e-2 * rtol
        res = advection.advect(
            scene, fil0, points, 0.0, t1, rtol=rtol, atol=atol, substep_fraction=fraction,
            **fil_tol,
        )  # fmt: skip
        if fraction:
            assert res.counters["n_substepped"] > 0
        dist = np.linalg.norm(res.tracer_positions[-1] - ref.tracer_positions[-1], axis=1)
        errors[rtol] = (dist[:-1].max(), dist[-1])
        # the far tracers' field is smooth: each step's error is within sqrt(3) (atol + rtol |X|)
        # (an RMS over 3 components), and over half a period errors add up with little growth
        bound = math.sqrt(3) * res.counters["n_steps"] * (atol + rtol * np.abs(far).max())
        assert errors[rtol][0] < bound
    # tolerance proportionality (order 5 with a 4th-order estimate: about 100^(4/5) to 100),
    # for the far tracers and for the close one alike, which crosses the bead surface, where
    # the velocity gradient jumps and the embedded estimate under-reads the error
    for k in range(2):
        assert errors[1e-6][k] / errors[1e-8][k] > 20


def test_advect_rejects_bad_input():
    scene = small_scene()
    fil0 = initial_positions(scene)
    with pytest.raises(ValueError, match="tracer_positions0"):
        advection.advect(scene, fil0, np.zeros((3, 2)), 0.0, 1.0)
    with pytest.raises(ValueError, match="filament positions"):
        advection.advect(scene, fil0[:-1], np.zeros((3, 3)), 0.0, 1.0)
    with pytest.raises(ValueError, match="sample_times"):
        advection.advect(scene, fil0, np.zeros((3, 3)), 0.0, 1.0, sample_times=[0.5, 2.0])
    with pytest.raises(ValueError, match="norm"):
        advection.advect(scene, fil0, np.zeros((3, 3)), 0.0, 1.0, norm="l1")
    with pytest.raises(ValueError, match="controller"):
        advection.advect(scene, fil0, np.zeros((3, 3)), 0.0, 1.0, controller="pid")
    with pytest.raises(ValueError, match="substep_fraction"):
        advection.advect(scene, fil0, np.zeros((3, 3)), 0.0, 1.0, substep_fraction=1.0)
    with pytest.raises(ValueError, match="substep_fraction"):
        advection.advect(scene, fil0, np.zeros((3, 3)), 0.0, 1.0, norm="rms", substep_fraction=0.1)


# --------------------------------------------------------------------------
# seeding
# --------------------------------------------------------------------------


def test_seed_rings_geometry():
    centre = np.array([0.1, -0.2, 0.03])
    pos, radius = advection.seed_rings(centre, n_rings=16, per_ring=64)
    assert pos.shape == (1024, 3) and radius.shape == (1024,)
    np.testing.assert_allclose(np.unique(radius), np.linspace(0.01, 0.16, 16))
    np.testing.assert_allclose(np.hypot(*(pos[:, :2] - centre[:2]).T), radius, rtol=1e-13)
    np.testing.assert_allclose(pos[:, 2], 0.05)
    np.testing.assert_allclose(pos.mean(axis=0)[:2], centre[:2], atol=1e-15)
    pos2, _ = advection.seed_rings(
        [0.0, 0.0], n_rings=1, per_ring=4, r_min=1.0, r_max=1.0, offset=0.0
    )
    np.testing.assert_allclose(pos2, [[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]], atol=1e-15)
    with pytest.raises(ValueError, match="r_min"):
        advection.seed_rings(centre, r_min=0.2, r_max=0.1)


def test_filament_midpoint():
    odd = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 5.0]])
    even = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [3.0, 1.0, 1.0], [4.0, 0.0, 0.0]])
    np.testing.assert_array_equal(advection.filament_midpoint(odd), [1.0, 1.0, 0.0])
    np.testing.assert_array_equal(advection.filament_midpoint(even), [2.0, 1.0, 1.0])


# --------------------------------------------------------------------------
# statistics
# --------------------------------------------------------------------------


def test_displacements_and_net_displacement():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(6, 5, 3))
    dx = statistics.cycle_displacements(x)
    assert dx.shape == (5, 5, 3)
    np.testing.assert_allclose(dx[2], x[3] - x[2])
    rho = statistics.net_displacements(dx)
    np.testing.assert_allclose(rho, x - x[0], atol=1e-14)
    msd = statistics.mean_square_displacement(rho)
    np.testing.assert_allclose(msd, np.mean(np.sum((x - x[0]) ** 2, axis=2), axis=1))


def test_msd_slope_random_walk_is_one():
    rng = np.random.default_rng(1)
    dx = rng.normal(scale=0.01, size=(200, 2000, 3))
    rho = statistics.net_displacements(dx)
    fit = statistics.msd_slope(rho, 20, 200)
    assert fit.n_points == 181
    assert abs(fit.slope - 1.0) < 0.05
    blocks = statistics.msd_slope_blocks(rho, n_groups=8, n_blocks=1)
    assert blocks.estimate.ci_low < 1.0 < blocks.estimate.ci_high


def test_msd_slope_ballistic_is_two():
    rng = np.random.default_rng(2)
    velocity = rng.normal(size=(1, 300, 3))
    dx = np.repeat(velocity, 50, axis=0)
    fit = statistics.msd_slope(statistics.net_displacements(dx))
    assert fit.slope == pytest.approx(2.0, abs=1e-12)
    assert fit.stderr < 1e-10
    assert (fit.q_min, fit.q_max) == (12, 50)


def test_loglog_fit_and_its_standard_error():
    rng = np.random.default_rng(3)
    q = np.arange(1, 101)
    noise = rng.normal(scale=0.05, size=q.size)
    slope, stderr, intercept = statistics.fit_loglog_slope(q, 3.0 * q**1.5 * np.exp(noise))
    expected_se = 0.05 / np.sqrt(np.sum((np.log(q) - np.log(q).mean()) ** 2))
    assert stderr == pytest.approx(expected_se, rel=0.25)
    assert abs(slope - 1.5) < 4 * expected_se
    assert intercept == pytest.approx(math.log(3.0), abs=0.1)


def test_ccdf_values():
    x, p = tails.component_ccdf(np.array([[[3.0, 0, 0]], [[-1.0, 0, 0]], [[2.0, 0, 0]]]), 0)
    np.testing.assert_array_equal(x, [1.0, 2.0, 3.0])
    np.testing.assert_allclose(p, [1.0, 2 / 3, 1 / 3])


def test_exponential_tail_rate_is_recovered():
    rng = np.random.default_rng(4)
    rate = 2.5
    samples = rng.laplace(scale=1 / rate, size=50_000)  # |X| ~ Exp(rate)
    fit = tails.fit_exponential_tail(samples, tail_fraction=0.1)
    assert fit.kind == "exponential" and fit.n_tail == 5000
    assert abs(fit.parameter - rate) < 3 * fit.stderr
    assert fit.stderr == pytest.approx(rate / math.sqrt(5000), rel=0.05)
    # a Pareto tail is not mistaken for this rate
    heavy = tails.fit_exponential_tail(rng.pareto(3.0, 50_000) + 1.0, tail_fraction=0.1)
    assert abs(heavy.parameter - rate) > 10 * heavy.stderr


def test_power_law_tail_exponent_is_recovered():
    rng = np.random.default_rng(5)
    alpha = 3.0
    signs = rng.choice([-1.0, 1.0], size=40_000)
    samples = signs * (rng.pareto(alpha, size=40_000) + 1.0)  # P(|X| > x) = x^-3, x >= 1
    fit = tails.fit_power_law_tail(samples, tail_fraction=0.1)
    assert fit.kind == "power_law" and fit.n_tail == 4000
    assert abs(fit.parameter - alpha) < 3 * fit.stderr
    fixed = tails.fit_power_law_tail(samples, threshold=2.0)
    assert abs(fixed.parameter - alpha) < 3 * fixed.stderr
    # a single Hill estimate cannot tell the tails apart (for a Laplace sample
    # at this threshold it is ~3 by coincidence), but its drift with the
    # threshold can: stable for a power law, growing for an exponential tail
    deep = tails.fit_power_law_tail(samples, tail_fraction=0.01)
    assert abs(deep.parameter - fit.parameter) < 3 * math.hypot(deep.stderr, fit.stderr)
    light = rng.laplace(size=40_000)
    shallow_l = tails.fit_power_law_tail(light, tail_fraction=0.1)
    deep_l = tails.fit_power_law_tail(light, tail_fraction=0.01)
    assert deep_l.parameter - shallow_l.parameter > 5 * math.hypot(deep_l.stderr, shallow_l.stderr)


def test_displacement_tail_fits_per_component():
    rng = np.random.default_rng(6)
    n = 30_000
    dx = np.stack(
        [
            (rng.pareto(3.0, n) + 1.0) * rng.choice([-1, 1], n),
            (rng.pareto(3.0, n) + 1.0) * rng.choice([-1, 1], n),
            rng.laplace(scale=0.5, size=n),
        ],
        axis=-1,
    ).reshape(100, 300, 3)
    for c in range(2):
        fit = tails.fit_tail("power_law", dx[..., c])
        assert fit.ci[0] < 3.0 < fit.ci[1]
    fit = tails.fit_tail("exponential", dx[..., 2])
    assert fit.ci[0] < 2.0 < fit.ci[1]
