"""Block-pentadiagonal LU of the Newton matrix against dense linear algebra."""

import numpy as np
import pytest

from filsim.initial import initial_positions
from filsim.integrate import N_COUNTERS
from filsim.integrate.blocks import block_lu, block_solve, newton_blocks
from filsim.integrate.newton_matrix import (
    FACTOR_BAND,
    FACTOR_BLOCKS,
    factor,
    planar_newton_blocks,
    planar_newton_lu,
    solve,
)
from filsim.model.jacobian import band_to_dense, jacobian_band, jacobian_band_tension_from
from filsim.scene import Scene


def _filament_jacobian(n_beads, dim, bend, rng):
    """Band Jacobian of a bent filament (N beads, dim 2 or 3) and its dense copy."""
    scene = Scene().replace({"filament.dim": dim}).at_resolution(n_beads)
    fparams, iparams = scene.packed()
    y = initial_positions(scene).ravel().copy()
    y += bend * scene.derived().rest_length * rng.standard_normal(y.size)
    half = 3 * dim - 1
    jac = np.empty((y.size, 2 * half + 1))
    jacobian_band(0.3, y, fparams, iparams, jac)
    return jac, band_to_dense(jac, y.size, half)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("n_beads", [3, 4, 7, 40])
@pytest.mark.parametrize("diag", [50.0, 50.0 + 3e4j, 1e6])
def test_block_solve_matches_dense(rng, dim, n_beads, diag):
    jac, dense_jac = _filament_jacobian(n_beads, dim, 0.05, rng)
    n = n_beads * dim
    dtype = complex if isinstance(diag, complex) else float
    blocks = np.zeros((n_beads, 5, dim, dim), dtype=dtype)
    newton_blocks(jac, diag, blocks, n_beads, dim)
    matrix = diag * np.eye(n) - dense_jac
    b = rng.standard_normal(n).astype(dtype)
    if dtype is complex:
        b += 1j * rng.standard_normal(n)
    assert block_lu(blocks, n_beads, dim) == 0
    x = b.copy()
    block_solve(blocks, n_beads, dim, x)
    expected = np.linalg.solve(matrix, b)
    # no pivoting between beads: the bound of a backward-stable solve, with the growth of
    # a diagonally dominant block matrix (a modest factor) folded into the constant
    bound = 1e3 * np.finfo(float).eps * np.linalg.cond(matrix) * np.abs(expected).max()
    np.testing.assert_allclose(x, expected, rtol=0, atol=bound)


def test_a_singular_pivot_block_is_reported_and_the_band_takes_over(rng):
    """A zero Jacobian with diag 0 gives a zero first block: the block LU names bead 0,
    and ``factor`` falls back on the pivoted banded LU, which solves a matrix whose
    diagonal blocks are singular but which is not."""
    n_beads, dim = 6, 2
    blocks = np.zeros((n_beads, 5, dim, dim))
    assert block_lu(blocks, n_beads, dim) == 1
    # a permutation-like matrix: zero diagonal blocks, identity coupling to the next bead
    n = n_beads * dim
    dense = np.zeros((n, n))
    for p in range(0, n_beads, 2):
        dense[dim * p : dim * p + dim, dim * (p + 1) : dim * (p + 2)] = np.eye(dim)
        dense[dim * (p + 1) : dim * (p + 2), dim * p : dim * p + dim] = np.eye(dim)
    half = 3 * dim - 1
    jac = np.zeros((n, 2 * half + 1))
    for r in range(n):
        for c in range(max(0, r - half), min(n, r + half + 1)):
            jac[r, half + c - r] = -dense[r, c]  # factor uses diag I - J
    lu = np.zeros((n, 3 * half + 1))
    pivots = np.zeros(n, dtype=np.int64)
    row_end = np.zeros(n, dtype=np.int64)
    counters = np.zeros(N_COUNTERS, dtype=np.int64)
    mode = factor(jac, 0.0, blocks, lu, pivots, row_end, n_beads, dim, False)
    assert mode == FACTOR_BAND
    b = rng.standard_normal(n)
    x = b.copy()
    solve(mode, blocks, lu, pivots, row_end, n_beads, dim, x, counters)
    np.testing.assert_allclose(dense @ x, b, atol=1e-12)
    # the filament's own matrices take the blocks
    jac, dense_jac = _filament_jacobian(n_beads, dim, 0.05, rng)
    mode = factor(jac, 50.0, blocks, lu, pivots, row_end, n_beads, dim, False)
    assert mode == FACTOR_BLOCKS


@pytest.mark.parametrize("n_beads", [3, 5, 64])
def test_planar_blocks_are_those_of_the_banded_jacobian(rng, n_beads):
    """The planar assembly equals diag I - J of jacobian_band_tension_from, shear included,
    to round-off, for a bent filament whose tension comes from another state."""
    scene = Scene().replace({"filament.mubar": 3.35e5}).at_resolution(n_beads)
    fparams, iparams = scene.packed()
    y = initial_positions(scene).ravel().copy()
    a = scene.derived().rest_length
    y += 0.2 * a * rng.standard_normal(y.size)
    other = y + 1e-3 * a * rng.standard_normal(y.size)
    half = 5
    jac = np.empty((y.size, 2 * half + 1))
    t = 0.3  # sin(omega t) != 0: the shear term is there
    jacobian_band_tension_from(t, y, other, fparams, iparams, jac)
    expected = np.zeros((n_beads, 5, 2, 2))
    newton_blocks(jac, 77.0, expected, n_beads, 2)
    got = np.zeros((n_beads, 5, 2, 2))
    planar_newton_blocks(t, y, other, fparams, iparams, 77.0, got)
    for p in range(n_beads):
        for j in range(5):
            if 0 <= p - 2 + j < n_beads:
                scale = np.abs(expected[p]).max()
                np.testing.assert_allclose(got[p, j], expected[p, j], rtol=0, atol=1e-13 * scale)


@pytest.mark.parametrize("n_beads", [3, 4, 5, 7, 64])
def test_planar_assembly_and_lu_in_one_pass_are_the_two_passes_to_the_bit(rng, n_beads):
    """planar_newton_lu is planar_newton_blocks followed by block_lu, every entry equal
    (also those outside the matrix, which the solve does not read)."""
    scene = Scene().replace({"filament.mubar": 3.35e5}).at_resolution(n_beads)
    fparams, iparams = scene.packed()
    a = scene.derived().rest_length
    y = initial_positions(scene).ravel().copy() + 0.2 * a * rng.standard_normal(2 * n_beads)
    other = y + 1e-3 * a * rng.standard_normal(y.size)
    two_passes = np.full((n_beads, 5, 2, 2), np.nan)
    one_pass = two_passes.copy()
    planar_newton_blocks(0.3, y, other, fparams, iparams, 77.0, two_passes)
    assert block_lu(two_passes, n_beads, 2) == 0
    assert planar_newton_lu(0.3, y, other, fparams, iparams, 77.0, one_pass) == 0
    np.testing.assert_array_equal(one_pass, two_passes)


def test_planar_one_pass_lu_reports_the_singular_bead_as_block_lu_does(rng):
    """With diag an eigenvalue of bead 0's block of J (no shear at t = 0, so the block is
    symmetric and its eigenvalues real), the first pivot is singular in both."""
    n_beads = 6
    scene = Scene().replace({"filament.mubar": 3.35e5}).at_resolution(n_beads)
    fparams, iparams = scene.packed()
    a = scene.derived().rest_length
    y = initial_positions(scene).ravel().copy() + 0.2 * a * rng.standard_normal(2 * n_beads)
    minus_j = np.zeros((n_beads, 5, 2, 2))
    planar_newton_blocks(0.0, y, y, fparams, iparams, 0.0, minus_j)
    diag = -np.linalg.eigvalsh(minus_j[0, 2])[0]
    two_passes = np.zeros_like(minus_j)
    planar_newton_blocks(0.0, y, y, fparams, iparams, diag, two_passes)
    assert block_lu(two_passes, n_beads, 2) == 1
    assert planar_newton_lu(0.0, y, y, fparams, iparams, diag, np.zeros_like(minus_j)) == 1
