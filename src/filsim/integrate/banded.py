"""Banded LU with threshold partial pivoting, the matching solve, and the band product.

Storage is row-major with a fixed diagonal offset: ``ab[r, kl + c - r]``
holds ``A[r, c]``. Row interchanges can let the upper bandwidth of U grow
from ``ku`` to ``kl + ku``, so ``ab`` needs ``2 * kl + ku + 1`` columns;
columns past ``kl + ku`` of the input must be zero.

Why threshold pivoting: the Rosenbrock iteration matrix ``I/(h gamma) - J``
is not symmetric (the shear adds a one-sided entry) and not definite when
the filament is compressed, so a pivot can be small; but it is nearly always
diagonally dominant, and swapping rows only when the diagonal is below
``threshold`` times the column maximum keeps the fill (and the work: kl*ku
instead of kl*(kl+ku) per column) to the unpivoted band while keeping the
growth bounded by ``1/threshold`` per step. ``threshold = 1`` is classical
partial pivoting (LAPACK ``dgbtrf``). Multipliers stay where they were
computed and the solve applies interchanges and eliminations in the same
order. ``row_end[r]`` records the last nonzero column of row ``r`` of U,
and the diagonal of U is stored as its reciprocal.

Why the bodies are written twice: the filament's bandwidths (5 in 2-D, 8 in
3-D) are passed to inlined bodies as constants, and the columns (rows in the
solve) that have the plain band (no fill from an interchange, away from the
last ``kl`` rows) take loops with constant bounds, which LLVM unrolls; the
rest take the general loops. Both paths do the same operations in the same
order, so the result does not depend on which one ran. When no row was
swapped, the forward substitution runs row by row over contiguous storage
(each row's update sums the same products in the same order as the
column-wise elimination).
"""

from __future__ import annotations

from numba import njit

PIVOT_THRESHOLD = 0.1


@njit(cache=True, error_model="numpy")
def band_lu(ab, n, kl, ku, pivots, row_end, threshold):
    """Factor the band matrix ``ab`` in place.

    Returns 0 on success or ``k + 1`` when column ``k`` has no nonzero pivot.
    ``pivots`` (n,) int64 receives the row interchanges, ``row_end`` (n,)
    int64 the extent of each row of U (both used by :func:`band_solve`).
    """
    if kl == 5 and ku == 5:
        return _band_lu_body(ab, n, 5, 5, pivots, row_end, threshold)
    if kl == 8 and ku == 8:
        return _band_lu_body(ab, n, 8, 8, pivots, row_end, threshold)
    return _band_lu_body(ab, n, kl, ku, pivots, row_end, threshold)


@njit(cache=True, error_model="numpy", inline="always")
def _band_lu_body(ab, n, kl, ku, pivots, row_end, threshold):
    for i in range(n):
        row_end[i] = min(i + ku, n - 1)
    for k in range(n):
        last_row = min(k + kl, n - 1)
        pivot_row = k
        best = abs(ab[k, kl])
        for i in range(k + 1, last_row + 1):
            val = abs(ab[i, kl + k - i])
            if val > best:
                best = val
                pivot_row = i
        if best == 0.0:
            pivots[k] = k
            return k + 1
        if abs(ab[k, kl]) >= threshold * best:
            pivot_row = k
        pivots[k] = pivot_row
        if pivot_row != k:
            last_col = max(row_end[k], row_end[pivot_row])
            for j in range(k, last_col + 1):
                tmp = ab[k, kl + j - k]
                ab[k, kl + j - k] = ab[pivot_row, kl + j - pivot_row]
                ab[pivot_row, kl + j - pivot_row] = tmp
            tmp_end = row_end[k]
            row_end[k] = row_end[pivot_row]
            row_end[pivot_row] = tmp_end
        inv_pivot = 1.0 / ab[k, kl]
        # the diagonal is not read again by the factorisation; keeping its
        # reciprocal turns the back substitution's divisions into products
        ab[k, kl] = inv_pivot
        end_k = row_end[k]
        if last_row == k + kl and end_k == k + ku:
            for d in range(1, kl + 1):
                i = k + d
                factor = ab[i, kl - d] * inv_pivot
                ab[i, kl - d] = factor
                for j in range(1, ku + 1):
                    ab[i, kl - d + j] -= factor * ab[k, kl + j]
                if end_k > row_end[i]:
                    row_end[i] = end_k
        else:
            for i in range(k + 1, last_row + 1):
                factor = ab[i, kl + k - i] * inv_pivot
                ab[i, kl + k - i] = factor
                for j in range(k + 1, end_k + 1):
                    ab[i, kl + j - i] -= factor * ab[k, kl + j - k]
                if end_k > row_end[i]:
                    row_end[i] = end_k
    return 0


@njit(cache=True, error_model="numpy")
def iteration_matrix(jac, diag, ab, n, half, clear_fill):
    """Write ``diag * I - J`` into ``ab`` for :func:`band_lu` (kl = ku = ``half``).

    ``jac`` holds J in band storage (n, 2 half + 1). The columns past the band
    (``ab[:, 2 half + 1:]``) must be zero; only row interchanges of a previous
    factorisation in ``ab`` write there, so they are cleared only when
    ``clear_fill`` says one happened (:func:`any_interchange`).
    """
    for r in range(n):
        for k in range(2 * half + 1):
            ab[r, k] = -jac[r, k]
        ab[r, half] += diag
    if clear_fill:
        for r in range(n):
            for k in range(2 * half + 1, 3 * half + 1):
                ab[r, k] = 0.0


@njit(cache=True, error_model="numpy")
def any_interchange(pivots, n):
    """Whether the last factorisation swapped rows (``pivots`` from :func:`band_lu`).

    After a failed factorisation the entries past the failing column are left
    from earlier calls; an interchange there only makes the answer True,
    which is the safe side.
    """
    for k in range(n):
        if pivots[k] != k:
            return True
    return False


@njit(cache=True, error_model="numpy")
def band_solve(ab, n, kl, pivots, row_end, rhs):
    """Overwrite ``rhs`` with the solution of ``A x = rhs`` using ``band_lu``'s output."""
    band_solve_known(ab, n, kl, pivots, row_end, rhs, any_interchange(pivots, n))


@njit(cache=True, error_model="numpy")
def band_solve_known(ab, n, kl, pivots, row_end, rhs, swapped):
    """:func:`band_solve` with ``swapped = any_interchange(pivots, n)`` already known
    (the stages of one step share a factorisation)."""
    if kl == 5:
        _band_solve_body(ab, n, 5, pivots, row_end, rhs, swapped)
    elif kl == 8:
        _band_solve_body(ab, n, 8, pivots, row_end, rhs, swapped)
    else:
        _band_solve_body(ab, n, kl, pivots, row_end, rhs, swapped)


@njit(cache=True, error_model="numpy", inline="always")
def _band_solve_body(ab, n, kl, pivots, row_end, rhs, swapped):
    if swapped:
        for k in range(n):
            p = pivots[k]
            if p != k:
                tmp = rhs[k]
                rhs[k] = rhs[p]
                rhs[p] = tmp
            xk = rhs[k]
            for i in range(k + 1, min(k + kl, n - 1) + 1):
                rhs[i] -= ab[i, kl + k - i] * xk
    else:
        # row i of L holds the multipliers of columns i - kl .. i - 1 in
        # ab[i, 0 .. kl - 1]; the column-wise elimination subtracts them in
        # that same order
        for i in range(1, min(kl, n)):
            acc = rhs[i]
            for k in range(0, i):
                acc -= ab[i, kl + k - i] * rhs[k]
            rhs[i] = acc
        for i in range(kl, n):
            acc = rhs[i]
            for c in range(kl):
                acc -= ab[i, c] * rhs[i - kl + c]
            rhs[i] = acc
    # the sum runs from the far end of the row to x_{k+1}, so that only its
    # last product waits for the value computed just before
    for k in range(n - 1, -1, -1):
        acc = rhs[k]
        end = row_end[k]
        if end == k + kl:
            for j in range(kl, 0, -1):
                acc -= ab[k, kl + j] * rhs[k + j]
        else:
            for j in range(end, k, -1):
                acc -= ab[k, kl + j - k] * rhs[j]
        rhs[k] = acc * ab[k, kl]


@njit(cache=True, error_model="numpy")
def band_matvec(jac, x, out, n, half):
    """Write ``out = A x`` for the (n, 2 half + 1) band matrix in ``jac`` (storage of
    :func:`filsim.model.jacobian.jacobian_band`: ``jac[r, half + c - r] = A[r, c]``)."""
    # the filament's bandwidths get loops with constant bounds, which unroll
    if half == 5:
        _band_matvec_body(jac, x, out, n, 5)
    elif half == 8:
        _band_matvec_body(jac, x, out, n, 8)
    else:
        _band_matvec_body(jac, x, out, n, half)


@njit(cache=True, error_model="numpy", inline="always")
def _band_matvec_body(jac, x, out, n, half):
    # interior rows have the full band; the same summation order as the edges
    for r in range(half, n - half):
        acc = 0.0
        for k in range(2 * half + 1):
            acc += jac[r, k] * x[r - half + k]
        out[r] = acc
    for r in range(min(half, n)):
        _band_row_product(jac, x, out, n, half, r)
    for r in range(max(half, n - half), n):
        _band_row_product(jac, x, out, n, half, r)


@njit(cache=True, error_model="numpy", inline="always")
def _band_row_product(jac, x, out, n, half, r):
    lo = max(0, r - half)
    hi = min(n - 1, r + half)
    acc = 0.0
    for col in range(lo, hi + 1):
        acc += jac[r, half + col - r] * x[col]
    out[r] = acc
