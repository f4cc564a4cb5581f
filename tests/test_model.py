"""Kernel-level tests of the model: energy, forces, right-hand side and banded Jacobian.

Everything here is checked against an independent route to the same quantity
(finite differences of the energy or of the right-hand side) or against an
exact invariant (translation and rotation invariance of the elastic energy).
"""

from __future__ import annotations

import numpy as np
import pytest

from filsim.integrate.banded import band_matvec
from filsim.model.forces import elastic_energy, elastic_forces
from filsim.model.jacobian import (
    band_to_dense,
    half_bandwidth,
    jacobian_band,
    jacobian_band_tension_from,
)
from filsim.model.rhs import (
    I_FLOW,
    P_KBEND,
    P_KSTRETCH,
    P_MU0,
    P_REST,
    is_autonomous,
    rhs,
    rhs_time_derivative,
    shear_rate_at,
)

EPS = np.finfo(np.float64).eps
N_BEADS = 12
# Central differences with step h = FD_STEP * a: the truncation error is (h^2/6) f''' ~
# (h/a)^2 ~ 1e-10 relative to f (derivatives of the energy scale with powers of 1/a), the
# round-off error is eps |f| / h ~ 2e-11 relative. 1e-7 leaves a margin of 1000.
FD_STEP = 1e-5
FD_RTOL = 1e-7


def _model(make_scene, dim, flow="periodic_shear"):
    scene = make_scene(
        {"filament.n_beads": N_BEADS, "filament.dim": dim, "filament.mubar": 1e4, "flow.kind": flow}
    )
    fparams, iparams = scene.packed()
    return scene, fparams, iparams


def _energy(flat, dim, fparams):
    bending, stretching = elastic_energy(
        flat, flat.size // dim, dim, fparams[P_KBEND], fparams[P_KSTRETCH], fparams[P_REST]
    )
    return bending + stretching


def _forces(flat, dim, fparams):
    out = np.empty_like(flat)
    n = flat.size // dim
    elastic_forces(flat, n, dim, fparams[P_KBEND], fparams[P_KSTRETCH], fparams[P_REST], out)
    return out


def _rhs(t, flat, fparams, iparams):
    out = np.empty_like(flat)
    rhs(t, flat, fparams, iparams, out)
    return out


# --------------------------------------------------------------------------
# energy and forces
# --------------------------------------------------------------------------


@pytest.mark.parametrize("dim", [2, 3])
def test_forces_are_minus_the_energy_gradient(make_scene, bent_chain, dim):
    _, fparams, _ = _model(make_scene, dim)
    a = fparams[P_REST]
    flat = bent_chain(N_BEADS, dim, a).ravel()
    forces = _forces(flat, dim, fparams)
    h = FD_STEP * a
    gradient = np.empty_like(flat)
    for k in range(flat.size):
        plus, minus = flat.copy(), flat.copy()
        plus[k] += h
        minus[k] -= h
        gradient[k] = (_energy(plus, dim, fparams) - _energy(minus, dim, fparams)) / (2 * h)
    assert np.max(np.abs(forces + gradient)) <= FD_RTOL * np.max(np.abs(forces))


@pytest.mark.parametrize("dim", [2, 3])
def test_internal_forces_have_no_net_force_or_torque(make_scene, bent_chain, dim):
    _, fparams, _ = _model(make_scene, dim)
    positions = bent_chain(N_BEADS, dim, fparams[P_REST])
    forces = _forces(positions.ravel(), dim, fparams).reshape(positions.shape)
    # Recursive summation of N terms errs by at most (N - 1) eps sum|terms| (Higham 2002,
    # eq. 4.4); the forces themselves carry a few eps of their bond-gradient terms, so allow 4x.
    bound = 4 * N_BEADS * EPS
    assert np.all(np.abs(forces.sum(axis=0)) <= bound * np.abs(forces).sum(axis=0))
    lever = np.linalg.norm(positions, axis=1) * np.linalg.norm(forces, axis=1)
    if dim == 2:
        torque = np.sum(positions[:, 0] * forces[:, 1] - positions[:, 1] * forces[:, 0])
        assert abs(torque) <= bound * lever.sum()
    else:
        torque = np.cross(positions, forces).sum(axis=0)
        assert np.all(np.abs(torque) <= bound * lever.sum())
    # and the forces are far from trivially zero
    assert np.abs(forces).max() > 1.0


@pytest.mark.parametrize("dim", [2, 3])
def test_energy_is_invariant_under_rigid_motion(make_scene, bent_chain, rng, dim):
    _, fparams, _ = _model(make_scene, dim)
    positions = bent_chain(N_BEADS, dim, fparams[P_REST])
    q, r = np.linalg.qr(rng.normal(size=(dim, dim)))
    moved = positions @ (q * np.sign(np.diag(r))).T + rng.normal(scale=5.0, size=dim)
    e0 = _energy(positions.ravel(), dim, fparams)
    e1 = _energy(np.ascontiguousarray(moved).ravel(), dim, fparams)
    # bond vectors change by round-off ~ eps * |offset| / a relative; 1e-10 is far above that
    assert e1 == pytest.approx(e0, rel=1e-10)


def test_bending_energy_convention_is_the_one_of_the_papers_numbers(make_scene):
    """H_B = (B/a) sum (1 - cos phi), i.e. (a B / 2) sum kappa^2 for small angles, and
    H_S = (H / 2a) sum (l - a)^2 (docs/model.md: not the paper's printed, twice larger form)."""
    scene, fparams, _ = _model(make_scene, 2)
    d = scene.derived()
    a, bend = d.rest_length, d.bending_modulus
    phi = 1e-3
    psi = np.arange(N_BEADS - 1) * phi  # a regular polygon arc: every joint turns by phi
    strain = 0.01
    bonds = a * (1 + strain) * np.column_stack([np.cos(psi), np.sin(psi)])
    positions = np.vstack([np.zeros(2), np.cumsum(bonds, axis=0)])
    h_b, h_s = elastic_energy(
        positions.ravel(), N_BEADS, 2, fparams[P_KBEND], fparams[P_KSTRETCH], fparams[P_REST]
    )
    joints = N_BEADS - 2
    assert h_b == pytest.approx((bend / a) * joints * (1 - np.cos(phi)), rel=1e-9)
    # small-angle limit (1 - cos phi = phi^2/2 - phi^4/24): relative difference phi^2/12
    assert h_b == pytest.approx(0.5 * a * bend * joints * (phi / a) ** 2, rel=phi**2)
    stretch = d.stretch_modulus
    assert h_s == pytest.approx(stretch / (2 * a) * (N_BEADS - 1) * (strain * a) ** 2, rel=1e-9)


def test_straight_filament_at_rest_feels_no_force(make_scene):
    _, fparams, _ = _model(make_scene, 3)
    a = fparams[P_REST]
    direction = np.array([0.6, 0.0, 0.8])
    positions = np.outer(np.arange(N_BEADS) * a, direction) + [0.1, -0.2, 0.3]
    forces = _forces(positions.ravel(), 3, fparams)
    # the bond lengths equal a to round-off: stretching forces ~ k_stretch * eps * a
    assert np.abs(forces).max() <= 64 * EPS * fparams[P_KSTRETCH] * a


# --------------------------------------------------------------------------
# right-hand side
# --------------------------------------------------------------------------


@pytest.mark.parametrize("flow", ["none", "steady_shear", "periodic_shear"])
def test_rhs_is_drag_times_force_plus_shear(make_scene, bent_chain, flow):
    scene, fparams, iparams = _model(make_scene, 2, flow)
    positions = bent_chain(N_BEADS, 2, fparams[P_REST])
    t = 0.3
    shear = scene.flow.shear_rate
    gdot = {"none": 0.0, "steady_shear": shear, "periodic_shear": shear * np.sin(0.6)}[flow]
    expected = fparams[P_MU0] * _forces(positions.ravel(), 2, fparams).reshape(positions.shape)
    expected[:, 0] += gdot * positions[:, 1]
    velocity = _rhs(t, positions.ravel(), fparams, iparams).reshape(positions.shape)
    np.testing.assert_allclose(velocity, expected, rtol=1e-13, atol=1e-13 * np.abs(expected).max())
    assert is_autonomous(iparams) == (flow != "periodic_shear")


@pytest.mark.parametrize("n_beads", [3, 4, 12, 64])
def test_planar_rhs_in_one_pass_is_forces_then_drag_then_flow_to_the_bit(
    make_scene, bent_chain, n_beads
):
    """The planar right-hand side (one pass over the bonds, no temporaries) does the
    arithmetic of elastic_forces, then the drag, then the shear, in the same order."""
    scene = make_scene({"filament.n_beads": n_beads, "filament.mubar": 1e4})
    fparams, iparams = scene.packed()
    flat = bent_chain(n_beads, 2, fparams[P_REST]).ravel()
    t = 0.3
    expected = _forces(flat, 2, fparams) * fparams[P_MU0]
    expected[0::2] += shear_rate_at(t, fparams, iparams[I_FLOW]) * flat[1::2]
    np.testing.assert_array_equal(_rhs(t, flat, fparams, iparams), expected)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("flow", ["none", "steady_shear", "periodic_shear"])
def test_rhs_time_derivative_matches_finite_difference(make_scene, bent_chain, dim, flow):
    _, fparams, iparams = _model(make_scene, dim, flow)
    flat = bent_chain(N_BEADS, dim, fparams[P_REST]).ravel()
    t, dt = 0.3, 1e-5
    analytic = np.empty_like(flat)
    rhs_time_derivative(t, flat, fparams, iparams, analytic)
    numeric = (_rhs(t + dt, flat, fparams, iparams) - _rhs(t - dt, flat, fparams, iparams)) / (
        2 * dt
    )
    # truncation (dt^2/6) S omega^3 |y| ~ 1e-10; round-off eps |f| / dt ~ 1e-9 for |f| ~ 50
    assert np.max(np.abs(analytic - numeric)) <= 1e-7 * max(1.0, np.abs(analytic).max())
    if flow == "periodic_shear":
        assert np.abs(analytic).max() > 0.1  # a real check, not 0 == 0
    else:
        assert np.all(analytic == 0.0)


# --------------------------------------------------------------------------
# Jacobian
# --------------------------------------------------------------------------


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("flow", ["none", "periodic_shear"])
def test_band_jacobian_matches_finite_differences(make_scene, bent_chain, dim, flow):
    _, fparams, iparams = _model(make_scene, dim, flow)
    a = fparams[P_REST]
    flat = bent_chain(N_BEADS, dim, a).ravel()
    n = flat.size
    half = half_bandwidth(dim)
    t = 0.3  # sin(omega t) = sin(0.6) != 0: the shear term is present
    band = np.full((n, 2 * half + 1), np.nan)  # every cell must be written
    jacobian_band(t, flat, fparams, iparams, band)
    assert np.all(np.isfinite(band))
    analytic = band_to_dense(band, n, half)

    h = FD_STEP * a
    numeric = np.empty((n, n))
    for k in range(n):
        plus, minus = flat.copy(), flat.copy()
        plus[k] += h
        minus[k] -= h
        numeric[:, k] = (_rhs(t, plus, fparams, iparams) - _rhs(t, minus, fparams, iparams)) / (
            2 * h
        )
    assert np.max(np.abs(analytic - numeric)) <= FD_RTOL * np.max(np.abs(analytic))

    rows, cols = np.indices((n, n))
    outside = np.abs(rows - cols) > half
    # rhs row r reads only beads within two of its own: outside the band the finite
    # differences are exactly zero, so the band is wide enough ...
    assert np.all(numeric[outside] == 0.0)
    # ... and not wider than needed (the outermost diagonals are used)
    assert np.any(numeric[np.abs(rows - cols) == half] != 0.0)
    # band cells that fall outside the matrix (first and last rows) hold zeros
    for r in range(n):
        for k in range(2 * half + 1):
            c = r + k - half
            if c < 0 or c >= n:
                assert band[r, k] == 0.0


@pytest.mark.parametrize("dim", [2, 3])
def test_jacobian_with_tension_from_another_state(make_scene, bent_chain, dim):
    """Taking the springs' tension from another state changes only each spring's
    transverse stiffness: by mu0 k_stretch (a/l_t - a/l) (I - u u^T) on its bond block,
    mapped to the beads through b_i = R_{i+1} - R_i; from the same state it is
    jacobian_band itself, to the bit."""
    _, fparams, iparams = _model(make_scene, dim)
    a = fparams[P_REST]
    flat = bent_chain(N_BEADS, dim, a).ravel()
    n = flat.size
    half = half_bandwidth(dim)
    t = 0.3
    plain = np.empty((n, 2 * half + 1))
    jacobian_band(t, flat, fparams, iparams, plain)
    same = np.full((n, 2 * half + 1), np.nan)
    jacobian_band_tension_from(t, flat, flat, fparams, iparams, same)
    assert np.array_equal(same, plain)

    rng = np.random.default_rng(3)
    other = flat + 0.05 * a * rng.standard_normal(n)
    split = np.full((n, 2 * half + 1), np.nan)
    jacobian_band_tension_from(t, flat, other, fparams, iparams, split)
    beads, beads_t = flat.reshape(-1, dim), other.reshape(-1, dim)
    bonds, bonds_t = np.diff(beads, axis=0), np.diff(beads_t, axis=0)
    lengths, lengths_t = np.linalg.norm(bonds, axis=1), np.linalg.norm(bonds_t, axis=1)
    n_bonds = N_BEADS - 1
    incidence = np.zeros((n_bonds * dim, n))  # bond vectors from bead positions
    for i in range(n_bonds):
        for c in range(dim):
            incidence[dim * i + c, dim * (i + 1) + c] = 1.0
            incidence[dim * i + c, dim * i + c] = -1.0
    blocks = np.zeros((n_bonds * dim, n_bonds * dim))
    for i in range(n_bonds):
        u = bonds[i] / lengths[i]
        shift = fparams[P_MU0] * fparams[P_KSTRETCH] * (a / lengths_t[i] - a / lengths[i])
        blocks[dim * i : dim * (i + 1), dim * i : dim * (i + 1)] = shift * (
            np.eye(dim) - np.outer(u, u)
        )
    expected = incidence.T @ blocks @ incidence
    got = band_to_dense(split, n, half) - band_to_dense(plain, n, half)
    scale = np.max(np.abs(band_to_dense(plain, n, half)))
    assert np.max(np.abs(got - expected)) <= 1e-12 * scale
    assert np.max(np.abs(expected)) > 1e-3 * scale  # the check sees a real change


def test_jacobian_of_shear_is_the_shear_rate(make_scene):
    """With no elastic forces (a straight filament at rest length) the only entries left
    in dense form are d(U_x)/dy = gdot(t) on each bead's block, plus the elastic Hessian."""
    scene, fparams, iparams = _model(make_scene, 2, "periodic_shear")
    n = 2 * N_BEADS
    half = half_bandwidth(2)
    flat = np.column_stack([np.zeros(N_BEADS), np.arange(N_BEADS) * fparams[P_REST]]).ravel()
    band_flow = np.empty((n, 2 * half + 1))
    jacobian_band(0.3, flat, fparams, iparams, band_flow)
    _, fparams_none, iparams_none = _model(make_scene, 2, "none")
    band_none = np.empty((n, 2 * half + 1))
    jacobian_band(0.3, flat, fparams_none, iparams_none, band_none)
    diff = band_to_dense(band_flow - band_none, n, half)
    expected = np.zeros((n, n))
    gdot = scene.flow.shear_rate * np.sin(scene.derived().omega * 0.3)
    for i in range(N_BEADS):
        expected[2 * i, 2 * i + 1] = gdot
    np.testing.assert_allclose(diff, expected, rtol=0, atol=1e-12 * np.abs(band_none).max())


@pytest.mark.parametrize("half", [2, 5, 8])
@pytest.mark.parametrize("n", [1, 3, 10, 11, 12, 17, 40])
def test_band_matvec_matches_dense_product(rng, half, n):
    # the filament's bandwidths (5, 8) take an unrolled path with separate edge rows
    jac = rng.standard_normal((n, 2 * half + 1))
    x = rng.standard_normal(n)
    out = np.full(n, np.nan)
    band_matvec(jac, x, out, n, half)
    np.testing.assert_allclose(out, band_to_dense(jac, n, half) @ x, rtol=1e-13, atol=1e-13)
