"""Banded LU factorisation with partial pivoting, and the matching solve.

Storage is row-major with a fixed diagonal offset: ``ab[r, kl + c - r]``
holds ``A[r, c]``. Row interchanges let the upper bandwidth of U grow from
``ku`` to ``kl + ku``, so ``ab`` needs ``2 * kl + ku + 1`` columns; columns
past ``kl + ku`` of the input must be zero. The factorisation follows the
scheme of LAPACK's ``dgbtrf`` (multipliers stay where they were computed and
the solve applies interchanges and eliminations in the same order), written
out here so that it runs inside numba-compiled time loops. The iteration
matrix of a Rosenbrock step is not symmetric (the shear adds a one-sided
entry) and not definite when the filament is compressed, hence the pivoting.
"""

from __future__ import annotations

from numba import njit


@njit(cache=True)
def band_lu(ab, n, kl, ku, pivots):
    """Factor the band matrix ``ab`` in place; return 0 or ``k + 1`` for a zero pivot at ``k``."""
    width = kl + ku
    for k in range(n):
        last_row = min(k + kl, n - 1)
        pivot_row = k
        best = abs(ab[k, kl])
        for i in range(k + 1, last_row + 1):
            val = abs(ab[i, kl + k - i])
            if val > best:
                best = val
                pivot_row = i
        pivots[k] = pivot_row
        if best == 0.0:
            return k + 1
        last_col = min(k + width, n - 1)
        if pivot_row != k:
            for j in range(k, last_col + 1):
                tmp = ab[k, kl + j - k]
                ab[k, kl + j - k] = ab[pivot_row, kl + j - pivot_row]
                ab[pivot_row, kl + j - pivot_row] = tmp
        inv_pivot = 1.0 / ab[k, kl]
        for i in range(k + 1, last_row + 1):
            factor = ab[i, kl + k - i] * inv_pivot
            ab[i, kl + k - i] = factor
            if factor != 0.0:
                for j in range(k + 1, last_col + 1):
                    ab[i, kl + j - i] -= factor * ab[k, kl + j - k]
    return 0


@njit(cache=True)
def band_solve(ab, n, kl, ku, pivots, rhs):
    """Overwrite ``rhs`` with the solution of ``A x = rhs`` using ``band_lu``'s output."""
    width = kl + ku
    for k in range(n):
        p = pivots[k]
        if p != k:
            tmp = rhs[k]
            rhs[k] = rhs[p]
            rhs[p] = tmp
        xk = rhs[k]
        if xk != 0.0:
            for i in range(k + 1, min(k + kl, n - 1) + 1):
                rhs[i] -= ab[i, kl + k - i] * xk
    for k in range(n - 1, -1, -1):
        acc = rhs[k]
        for j in range(k + 1, min(k + width, n - 1) + 1):
            acc -= ab[k, kl + j - k] * rhs[j]
        rhs[k] = acc / ab[k, kl]
