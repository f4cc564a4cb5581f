"""Rotne-Prager-Yamakawa mobility kernels (filsim.model.mobility).

The analytic values are written out here independently of the kernels: the
two-bead tensor from its textbook form (module docstring of mobility.py),
the Stokeslet ``(I + rr)/(8 pi eta r)`` for the far field.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from filsim.model.mobility import (
    PARALLEL_MIN_BEADS,
    rpy_block_row_sums,
    rpy_matrix,
    rpy_velocities,
    rpy_velocities_serial,
)

ETA = 10.0
RADIUS = 0.0025  # d/2 of the paper's beads
MU0 = 1.0 / (6.0 * math.pi * ETA * RADIUS)


def rpy_pair(sep, eta=ETA, radius=RADIUS):
    """Textbook RPY block M_ij for the separation vector ``sep`` (3,) or (2,)."""
    r = np.linalg.norm(sep)
    rr = np.outer(sep, sep) / r**2
    eye = np.eye(sep.size)
    if r >= 2 * radius:
        return ((1 + 2 * radius**2 / (3 * r**2)) * eye + (1 - 2 * radius**2 / r**2) * rr) / (
            8 * math.pi * eta * r
        )
    return ((1 - 9 * r / (32 * radius)) * eye + 3 * r / (32 * radius) * rr) / (
        6 * math.pi * eta * radius
    )


def random_cloud(rng, n, dim, box):
    """``n`` random beads in a cube of side ``box`` (flat, interleaved)."""
    return rng.uniform(0.0, box, size=n * dim)


def overlapping_pairs(flat, dim, radius=RADIUS):
    pos = flat.reshape(-1, dim)
    dist = np.linalg.norm(pos[:, None] - pos[None, :], axis=-1)
    return int(np.sum(np.triu(dist < 2 * radius, 1)))


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("box", [0.01, 0.05, 1.0])
def test_matrix_is_symmetric_positive_definite(rng, dim, box):
    """Dense clouds (most pairs overlapping), loose ones and far-apart ones."""
    for _ in range(5):
        flat = random_cloud(rng, 40, dim, box)
        mat = rpy_matrix(flat, 40, dim, ETA, RADIUS)
        assert np.array_equal(mat, mat.T)
        assert np.linalg.eigvalsh(mat).min() > 0.0
    if box == 0.01:
        assert overlapping_pairs(flat, dim) > 100  # the overlap branch is exercised


@pytest.mark.parametrize("dim", [2, 3])
def test_two_beads_match_the_analytic_tensor(rng, dim):
    # distances on both sides of contact r = 2a, and exactly at it
    for r in [0.1, 0.5, 1.0, 1.5, 1.999, 2.0, 2.5, 4.0, 20.0]:
        direction = rng.normal(size=dim)
        sep = r * RADIUS * direction / np.linalg.norm(direction)
        flat = np.concatenate([sep + 0.3, np.full(dim, 0.3)])
        mat = rpy_matrix(flat, 2, dim, ETA, RADIUS)
        np.testing.assert_allclose(mat[:dim, :dim], MU0 * np.eye(dim), rtol=1e-15)
        np.testing.assert_allclose(mat[dim:, dim:], MU0 * np.eye(dim), rtol=1e-15)
        np.testing.assert_allclose(mat[:dim, dim:], rpy_pair(sep), rtol=1e-12, atol=1e-15 * MU0)
    # the two branches meet at contact: mu0 [(7/16) I + (3/16) rr]
    sep = np.zeros(dim)
    sep[0] = 2 * RADIUS
    expected = MU0 * np.diag([10 / 16] + [7 / 16] * (dim - 1))
    np.testing.assert_allclose(rpy_pair(sep), expected, rtol=1e-14)
    sep_inside = sep * (1 - 1e-12)
    np.testing.assert_allclose(rpy_pair(sep_inside), expected, rtol=1e-10)


def test_far_field_tends_to_the_stokeslet(rng):
    """Relative deviation from (I + rr)/(8 pi eta r) is O(a^2/r^2): ratios ~4 per doubling."""
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    deviations = []
    distances = RADIUS * np.array([10.0, 20.0, 40.0, 80.0])
    for r in distances:
        flat = np.concatenate([np.zeros(3), r * direction])
        block = rpy_matrix(flat, 2, 3, ETA, RADIUS)[:3, 3:]
        stokeslet = (np.eye(3) + np.outer(direction, direction)) / (8 * math.pi * ETA * r)
        deviations.append(np.linalg.norm(block - stokeslet, 2) / np.linalg.norm(stokeslet, 2))
    deviations = np.array(deviations)
    scaled = deviations * (distances / RADIUS) ** 2
    # the deviation is (2/3) a^2/r^2 (I - 3 rr), of norm (4/3) a^2/r^2 over |G| = 2/(8 pi eta r)
    np.testing.assert_allclose(scaled, 2.0 / 3.0, rtol=1e-9)
    np.testing.assert_allclose(deviations[:-1] / deviations[1:], 4.0, rtol=1e-9)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("n", [PARALLEL_MIN_BEADS // 2, 3 * PARALLEL_MIN_BEADS])
def test_matrix_free_product_equals_dense_product(rng, dim, n):
    flat = random_cloud(rng, n, dim, 0.02 * n**0.5)
    forces = rng.normal(size=n * dim)
    dense = rpy_matrix(flat, n, dim, ETA, RADIUS) @ forces
    for kernel in (rpy_velocities, rpy_velocities_serial):
        out = np.empty(n * dim)
        kernel(flat, forces, n, dim, ETA, RADIUS, out)
        np.testing.assert_allclose(out, dense, rtol=1e-12, atol=1e-13 * np.abs(dense).max())


@pytest.mark.parametrize("dim", [2, 3])
def test_parallel_and_serial_products_agree(rng, dim):
    n = 4 * PARALLEL_MIN_BEADS  # well into the parallel path
    flat = random_cloud(rng, n, dim, 0.3)
    forces = rng.normal(size=n * dim)
    par = np.empty(n * dim)
    ser = np.empty(n * dim)
    rpy_velocities(flat, forces, n, dim, ETA, RADIUS, par)
    rpy_velocities_serial(flat, forces, n, dim, ETA, RADIUS, ser)
    np.testing.assert_allclose(par, ser, rtol=1e-14, atol=1e-15 * np.abs(ser).max())


def test_planar_block_is_the_in_plane_part_of_the_3d_tensor(rng):
    n = 12
    flat2 = random_cloud(rng, n, 2, 0.03)
    flat3 = np.column_stack([flat2.reshape(n, 2), np.zeros(n)]).ravel()
    mat2 = rpy_matrix(flat2, n, 2, ETA, RADIUS)
    mat3 = rpy_matrix(flat3, n, 3, ETA, RADIUS)
    keep = np.array([3 * i + c for i in range(n) for c in range(2)])
    np.testing.assert_allclose(mat2, mat3[np.ix_(keep, keep)], rtol=1e-14, atol=0)
    # z forces of a planar configuration move nothing in plane, and in-plane ones nothing in z
    zrows = np.arange(2, 3 * n, 3)
    assert np.all(mat3[np.ix_(zrows, keep)] == 0.0)


def test_mobility_rotates_with_the_configuration(rng):
    n = 10
    flat = random_cloud(rng, n, 3, 0.03)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    rotated = (flat.reshape(n, 3) @ q.T + 0.7).ravel()  # rotation and translation
    big_q = np.kron(np.eye(n), q)
    np.testing.assert_allclose(
        rpy_matrix(rotated, n, 3, ETA, RADIUS),
        big_q @ rpy_matrix(flat, n, 3, ETA, RADIUS) @ big_q.T,
        rtol=1e-10,
        atol=1e-13 * MU0,
    )


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("n", [PARALLEL_MIN_BEADS // 2, 2 * PARALLEL_MIN_BEADS])
def test_block_row_sums_dominate_the_mobility(rng, dim, n):
    """D = blockdiag(sum_j M_ij) satisfies D >= M: eigenvalues of D^-1 M in (0, 1]."""
    flat = random_cloud(rng, n, dim, 0.02)  # dense: many overlapping pairs
    mat = rpy_matrix(flat, n, dim, ETA, RADIUS)
    sums = np.zeros((n, dim, dim))
    rpy_block_row_sums(flat, n, dim, ETA, RADIUS, sums)
    expected = mat.reshape(n, dim, n, dim).sum(axis=2)
    np.testing.assert_allclose(sums, expected, rtol=1e-12, atol=1e-14 * MU0)
    big_d = np.zeros_like(mat)
    for i in range(n):
        big_d[dim * i : dim * i + dim, dim * i : dim * i + dim] = sums[i]
    ratios = np.linalg.eigvals(np.linalg.solve(big_d, mat)).real
    assert ratios.min() > 0.0
    assert ratios.max() <= 1.0 + 1e-12
    # uniform forcing is the equality case
    uniform = np.tile(rng.normal(size=dim), n)
    np.testing.assert_allclose(mat @ uniform, big_d @ uniform, rtol=1e-12)
