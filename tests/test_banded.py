"""Banded LU and solve against dense linear algebra, with and without interchanges."""

import numpy as np
import pytest

from filsim.integrate.banded import (
    PIVOT_THRESHOLD,
    any_interchange,
    band_lu,
    band_solve,
    band_solve_known,
    iteration_matrix,
)
from filsim.model.jacobian import band_to_dense


def _random_band(rng, n, half, dominance):
    """(n, 3 half + 1) band storage of a random matrix, zero outside the matrix."""
    ab = np.zeros((n, 3 * half + 1))
    for r in range(n):
        for k in range(2 * half + 1):
            if 0 <= r - half + k < n:
                ab[r, k] = rng.standard_normal()
        ab[r, half] += dominance
    return ab


def _factor_and_solve(ab, n, half, b, threshold):
    lu = ab.copy()
    pivots = np.empty(n, dtype=np.int64)
    row_end = np.empty(n, dtype=np.int64)
    info = band_lu(lu, n, half, half, pivots, row_end, threshold)
    x = b.copy()
    if info == 0:
        band_solve(lu, n, half, pivots, row_end, x)
    return info, x, pivots


# half 5 and 8 take the constant-bandwidth bodies (2-D and 3-D filaments), 3 the general one
@pytest.mark.parametrize("half", [3, 5, 8])
@pytest.mark.parametrize("n", [1, 4, 9, 17, 120])
@pytest.mark.parametrize("dominance", [0.0, 40.0])
@pytest.mark.parametrize("threshold", [PIVOT_THRESHOLD, 1.0])
def test_solve_matches_dense(rng, half, n, dominance, threshold):
    ab = _random_band(rng, n, half, dominance)
    dense = band_to_dense(ab, n, half)
    b = rng.standard_normal(n)
    info, x, _ = _factor_and_solve(ab, n, half, b, threshold)
    assert info == 0
    expected = np.linalg.solve(dense, b)
    # backward-stable elimination: error bounded by cond(A) times a modest
    # multiple of the unit round-off (growth is at most 1/threshold per column)
    bound = 1e3 * np.finfo(float).eps * np.linalg.cond(dense) * np.abs(expected).max()
    np.testing.assert_allclose(x, expected, rtol=0, atol=bound)


def test_both_paths_are_exercised(rng):
    """Without dominance the threshold forces interchanges; with it there are none."""
    n, half = 60, 5
    b = rng.standard_normal(n)
    _, _, pivots_weak = _factor_and_solve(_random_band(rng, n, half, 0.0), n, half, b, 1.0)
    _, _, pivots_strong = _factor_and_solve(_random_band(rng, n, half, 40.0), n, half, b, 1.0)
    assert (pivots_weak != np.arange(n)).any()
    assert (pivots_strong == np.arange(n)).all()


def test_singular_column_is_reported(rng):
    n, half = 30, 5
    ab = _random_band(rng, n, half, 10.0)
    # column 12 zero within its band: no pivot can be found there
    for r in range(n):
        c = 12
        if abs(c - r) <= half:
            ab[r, half + c - r] = 0.0
    info, _, _ = _factor_and_solve(ab, n, half, rng.standard_normal(n), PIVOT_THRESHOLD)
    assert info == 13


def test_iteration_matrix_after_a_pivoted_factorisation(rng):
    """Refilling the work array in place gives the fresh matrix: the fill that row
    interchanges left past the band is cleared when any_interchange says so."""
    n, half = 40, 5
    jac = _random_band(rng, n, half, 0.0)[:, : 2 * half + 1]
    work = np.zeros((n, 3 * half + 1))
    pivots = np.empty(n, dtype=np.int64)
    row_end = np.empty(n, dtype=np.int64)
    iteration_matrix(jac, 0.1, work, n, half, False)
    assert band_lu(work, n, half, half, pivots, row_end, 1.0) == 0
    dirty = any_interchange(pivots, n)
    assert dirty and np.any(work[:, 2 * half + 1 :] != 0.0)
    iteration_matrix(jac, 50.0, work, n, half, dirty)
    fresh = np.zeros((n, 3 * half + 1))
    iteration_matrix(jac, 50.0, fresh, n, half, False)
    np.testing.assert_array_equal(work, fresh)
    # and the refilled matrix solves like a fresh one
    b = rng.standard_normal(n)
    _, x_work, pivots_work = _factor_and_solve(work, n, half, b, PIVOT_THRESHOLD)
    _, x_fresh, _ = _factor_and_solve(fresh, n, half, b, PIVOT_THRESHOLD)
    np.testing.assert_array_equal(x_work, x_fresh)
    assert not any_interchange(pivots_work, n)  # diagonally dominant at diag 50


@pytest.mark.parametrize("half", [3, 5, 8])
def test_row_wise_and_column_wise_substitution_agree(rng, half):
    """Without interchanges the solve runs row by row; the column-wise path (taken
    when rows were swapped) sums the same products in the same order, so forcing
    it gives the same bits."""
    n = 50
    lu = _random_band(rng, n, half, 40.0)
    pivots = np.empty(n, dtype=np.int64)
    row_end = np.empty(n, dtype=np.int64)
    assert band_lu(lu, n, half, half, pivots, row_end, PIVOT_THRESHOLD) == 0
    assert not any_interchange(pivots, n)
    b = rng.standard_normal(n)
    row_wise, column_wise = b.copy(), b.copy()
    band_solve_known(lu, n, half, pivots, row_end, row_wise, False)
    band_solve_known(lu, n, half, pivots, row_end, column_wise, True)
    np.testing.assert_array_equal(row_wise, column_wise)
