"""Block-pentadiagonal LU of the filament's Newton matrices, real or complex.

Bead ``p`` interacts with beads ``p-2 .. p+2``, so a Newton matrix
``diag * I - J`` of the filament is block pentadiagonal with ``dim x dim``
blocks. Storage: ``blocks[p, j]`` (shape ``(n_beads, 5, dim, dim)``) holds the
block of beads ``(p, p - 2 + j)``; blocks that would lie outside the matrix
are zero and never read.

Why a block factorisation next to the banded one (:mod:`.banded`): the same
matrix as a scalar band (``kl = ku = 3 dim - 1``) costs the same number of
products, but the banded LU looks for a pivot in every column, tracks the
fill that interchanges cause and, in the solves, waits on each row in turn.
Here each block column is one small inverse and six fixed-size block
products, which the compiler unrolls, and the solves wait on beads instead of
rows. There is no pivoting between beads: the diagonal block is inverted
whole (which covers the shear's one-sided entry and any rotation of the
stiff direction within a bead), and a block whose determinant is below
``PIVOT_FLOOR`` times the product of its rows' 1-norms is reported, so that the
caller can fall back on the pivoted banded LU. On the filament the Newton
matrix is dominated by its diagonal blocks (the stiff springs and bending
couple neighbours at most as strongly as a bead to itself), so this happens
only for matrices far from the ones Newton needs.

The functions are generic in the element type: compiled for complex arrays
they factor ``(alpha + i beta) I - J`` as the Radau IIA method needs.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# |det D| below this times the product of D's row norms counts as singular
PIVOT_FLOOR = 1e-10


@njit(cache=True, error_model="numpy")
def newton_blocks(jac, diag, blocks, n_beads, dim):
    """Write ``diag * I - J`` into ``blocks`` from ``J`` in band storage.

    ``jac`` is (n, 2 half + 1) with ``jac[r, half + c - r] = J[r, c]``
    (:func:`filsim.model.jacobian.jacobian_band`), ``half = 3 dim - 1``;
    ``diag`` is real or complex, like ``blocks``.
    """
    if dim == 2:
        _newton_blocks_body(jac, diag, blocks, n_beads, 2)
    else:
        _newton_blocks_body(jac, diag, blocks, n_beads, 3)


@njit(cache=True, error_model="numpy", inline="always")
def _newton_blocks_body(jac, diag, blocks, n_beads, dim):
    half = 3 * dim - 1
    for p in range(n_beads):
        for j in range(5):
            q = p - 2 + j
            if q < 0 or q >= n_beads:
                continue
            for a in range(dim):
                r = dim * p + a
                for b in range(dim):
                    blocks[p, j, a, b] = -jac[r, half + dim * (q - p) + b - a]
        for a in range(dim):
            blocks[p, 2, a, a] += diag


@njit(cache=True, error_model="numpy")
def block_lu(blocks, n_beads, dim):
    """Factor ``blocks`` in place; return 0, or ``p + 1`` if bead ``p``'s pivot block is
    (numerically) singular.

    After the call ``blocks[p, 0:2]`` hold the multipliers ``L`` of beads
    ``p-2, p-1``, ``blocks[p, 2]`` the inverse of the pivot block and
    ``blocks[p, 3:5]`` the blocks of ``U`` (:func:`block_solve` reads them).
    """
    if dim == 2:
        return _block_lu_planar(blocks, n_beads)
    return _block_lu_body(blocks, n_beads, 3)


@njit(cache=True, error_model="numpy", inline="always")
def _block_lu_planar(blocks, n_beads):
    # 2x2 blocks written out in scalars: the loop-carried chain (the pivot's inverse,
    # the multipliers, the next pivot's update) is then straight-line code
    for k in range(n_beads):
        singular, p00, p01, p10, p11 = planar_inverse(
            blocks[k, 2, 0, 0], blocks[k, 2, 0, 1], blocks[k, 2, 1, 0], blocks[k, 2, 1, 1]
        )
        if singular:
            return k + 1
        blocks[k, 2, 0, 0] = p00
        blocks[k, 2, 0, 1] = p01
        blocks[k, 2, 1, 0] = p10
        blocks[k, 2, 1, 1] = p11
        u1_00 = blocks[k, 3, 0, 0]
        u1_01 = blocks[k, 3, 0, 1]
        u1_10 = blocks[k, 3, 1, 0]
        u1_11 = blocks[k, 3, 1, 1]
        u2_00 = blocks[k, 4, 0, 0]
        u2_01 = blocks[k, 4, 0, 1]
        u2_10 = blocks[k, 4, 1, 0]
        u2_11 = blocks[k, 4, 1, 1]
        for dd in range(1, 3):
            i = k + dd
            if i >= n_beads:
                break
            jl = 2 - dd
            x00 = blocks[i, jl, 0, 0]
            x01 = blocks[i, jl, 0, 1]
            x10 = blocks[i, jl, 1, 0]
            x11 = blocks[i, jl, 1, 1]
            l00 = x00 * p00 + x01 * p10
            l01 = x00 * p01 + x01 * p11
            l10 = x10 * p00 + x11 * p10
            l11 = x10 * p01 + x11 * p11
            blocks[i, jl, 0, 0] = l00
            blocks[i, jl, 0, 1] = l01
            blocks[i, jl, 1, 0] = l10
            blocks[i, jl, 1, 1] = l11
            # A_im -= L U_km for m = k+1 (block 3 of row k) and k+2 (block 4)
            ju = 3 - dd
            blocks[i, ju, 0, 0] -= l00 * u1_00 + l01 * u1_10
            blocks[i, ju, 0, 1] -= l00 * u1_01 + l01 * u1_11
            blocks[i, ju, 1, 0] -= l10 * u1_00 + l11 * u1_10
            blocks[i, ju, 1, 1] -= l10 * u1_01 + l11 * u1_11
            if k + 2 < n_beads:
                ju = 4 - dd
                blocks[i, ju, 0, 0] -= l00 * u2_00 + l01 * u2_10
                blocks[i, ju, 0, 1] -= l00 * u2_01 + l01 * u2_11
                blocks[i, ju, 1, 0] -= l10 * u2_00 + l11 * u2_10
                blocks[i, ju, 1, 1] -= l10 * u2_01 + l11 * u2_11
    return 0


@njit(cache=True, error_model="numpy", inline="always")
def planar_inverse(a, b, c, d):
    """``(singular, i00, i01, i10, i11)``: the inverse of the 2x2 block ``[[a, b], [c, d]]``
    by its adjugate, or ``singular`` when its determinant is below PIVOT_FLOOR times the
    product of its rows' 1-norms (the inverse is then zero)."""
    det = a * d - b * c
    if not _mag(det) > PIVOT_FLOOR * ((_mag(a) + _mag(b)) * (_mag(c) + _mag(d))):
        zero = 0.0 * a
        return True, zero, zero, zero, zero
    inv = 1.0 / det
    return False, d * inv, -b * inv, -c * inv, a * inv


@njit(cache=True, error_model="numpy", inline="always")
def _mag(x):
    """``|Re x| + |Im x|``: a magnitude within sqrt(2) of ``|x|``, without a square root."""
    return abs(x.real) + abs(x.imag)


@njit(cache=True, error_model="numpy", inline="always")
def _invert_in_place(m, dim):
    """Invert the (dim, dim) block ``m`` (dim 2 or 3) by its adjugate; return False when
    the determinant is below PIVOT_FLOOR times the product of the rows' 1-norms."""
    if dim == 2:
        singular, i00, i01, i10, i11 = planar_inverse(m[0, 0], m[0, 1], m[1, 0], m[1, 1])
        if singular:
            return False
        m[0, 0] = i00
        m[0, 1] = i01
        m[1, 0] = i10
        m[1, 1] = i11
        return True
    c00 = m[1, 1] * m[2, 2] - m[1, 2] * m[2, 1]
    c01 = m[1, 2] * m[2, 0] - m[1, 0] * m[2, 2]
    c02 = m[1, 0] * m[2, 1] - m[1, 1] * m[2, 0]
    det = m[0, 0] * c00 + m[0, 1] * c01 + m[0, 2] * c02
    scale = 1.0
    for i in range(3):
        scale *= _mag(m[i, 0]) + _mag(m[i, 1]) + _mag(m[i, 2])
    if not _mag(det) > PIVOT_FLOOR * scale:
        return False
    inv = 1.0 / det
    i01 = (m[0, 2] * m[2, 1] - m[0, 1] * m[2, 2]) * inv
    i02 = (m[0, 1] * m[1, 2] - m[0, 2] * m[1, 1]) * inv
    i11 = (m[0, 0] * m[2, 2] - m[0, 2] * m[2, 0]) * inv
    i12 = (m[0, 2] * m[1, 0] - m[0, 0] * m[1, 2]) * inv
    i21 = (m[0, 1] * m[2, 0] - m[0, 0] * m[2, 1]) * inv
    i22 = (m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]) * inv
    m[0, 0] = c00 * inv
    m[1, 0] = c01 * inv
    m[2, 0] = c02 * inv
    m[0, 1] = i01
    m[0, 2] = i02
    m[1, 1] = i11
    m[1, 2] = i12
    m[2, 1] = i21
    m[2, 2] = i22
    return True


@njit(cache=True, error_model="numpy", inline="always")
def _block_lu_body(blocks, n_beads, dim):
    tmp = np.empty((dim, dim), dtype=blocks.dtype)
    for k in range(n_beads):
        pivot = blocks[k, 2]
        if not _invert_in_place(pivot, dim):
            return k + 1
        # rows k+1 and k+2 hold the blocks of column k at j = 1 and j = 0
        for d in range(1, 3):
            i = k + d
            if i >= n_beads:
                break
            jl = 2 - d
            # L_ik = A_ik D_k^-1
            for a in range(dim):
                for b in range(dim):
                    acc = blocks[i, jl, a, 0] * pivot[0, b]
                    for c in range(1, dim):
                        acc += blocks[i, jl, a, c] * pivot[c, b]
                    tmp[a, b] = acc
            for a in range(dim):
                for b in range(dim):
                    blocks[i, jl, a, b] = tmp[a, b]
            # A_im -= L_ik U_km for m = k+1, k+2 (U_km = blocks[k, 2 + m - k])
            for e in range(1, 3):
                m = k + e
                if m >= n_beads:
                    break
                ju = 2 + e - d
                for a in range(dim):
                    for b in range(dim):
                        acc = blocks[i, ju, a, b]
                        for c in range(dim):
                            acc -= tmp[a, c] * blocks[k, 2 + e, c, b]
                        blocks[i, ju, a, b] = acc
    return 0


@njit(cache=True, error_model="numpy")
def block_solve(blocks, n_beads, dim, rhs):
    """Overwrite ``rhs`` (flat, interleaved like the state) with the solution of
    ``A x = rhs``, from :func:`block_lu`'s factors."""
    if dim == 2:
        _block_solve_planar(blocks, n_beads, rhs)
    else:
        _block_solve_body(blocks, n_beads, 3, rhs)


@njit(cache=True, error_model="numpy", inline="always")
def _block_solve_planar(blocks, n_beads, rhs):
    # the previous two beads' values are kept in scalars, so the chain is per bead
    z0m2 = 0.0 * rhs[0]
    z1m2 = z0m2
    z0m1 = rhs[0]
    z1m1 = rhs[1]
    for p in range(1, n_beads):
        z0 = rhs[2 * p] - (blocks[p, 1, 0, 0] * z0m1 + blocks[p, 1, 0, 1] * z1m1)
        z1 = rhs[2 * p + 1] - (blocks[p, 1, 1, 0] * z0m1 + blocks[p, 1, 1, 1] * z1m1)
        if p >= 2:
            z0 -= blocks[p, 0, 0, 0] * z0m2 + blocks[p, 0, 0, 1] * z1m2
            z1 -= blocks[p, 0, 1, 0] * z0m2 + blocks[p, 0, 1, 1] * z1m2
        rhs[2 * p] = z0
        rhs[2 * p + 1] = z1
        z0m2 = z0m1
        z1m2 = z1m1
        z0m1 = z0
        z1m1 = z1
    x0p2 = 0.0 * rhs[0]
    x1p2 = x0p2
    x0p1 = x0p2
    x1p1 = x0p2
    for p in range(n_beads - 1, -1, -1):
        r0 = rhs[2 * p]
        r1 = rhs[2 * p + 1]
        if p + 1 < n_beads:
            r0 -= blocks[p, 3, 0, 0] * x0p1 + blocks[p, 3, 0, 1] * x1p1
            r1 -= blocks[p, 3, 1, 0] * x0p1 + blocks[p, 3, 1, 1] * x1p1
        if p + 2 < n_beads:
            r0 -= blocks[p, 4, 0, 0] * x0p2 + blocks[p, 4, 0, 1] * x1p2
            r1 -= blocks[p, 4, 1, 0] * x0p2 + blocks[p, 4, 1, 1] * x1p2
        x0 = blocks[p, 2, 0, 0] * r0 + blocks[p, 2, 0, 1] * r1
        x1 = blocks[p, 2, 1, 0] * r0 + blocks[p, 2, 1, 1] * r1
        rhs[2 * p] = x0
        rhs[2 * p + 1] = x1
        x0p2 = x0p1
        x1p2 = x1p1
        x0p1 = x0
        x1p1 = x1


@njit(cache=True, error_model="numpy", inline="always")
def _block_solve_body(blocks, n_beads, dim, rhs):
    # forward: z_p = b_p - L_p,p-1 z_p-1 - L_p,p-2 z_p-2
    for p in range(1, n_beads):
        for a in range(dim):
            acc = rhs[dim * p + a]
            for c in range(dim):
                acc -= blocks[p, 1, a, c] * rhs[dim * (p - 1) + c]
            if p >= 2:
                for c in range(dim):
                    acc -= blocks[p, 0, a, c] * rhs[dim * (p - 2) + c]
            rhs[dim * p + a] = acc
    # backward: x_p = D_p^-1 (z_p - U_p,p+1 x_p+1 - U_p,p+2 x_p+2)
    z = np.empty(dim, dtype=rhs.dtype)
    for p in range(n_beads - 1, -1, -1):
        for a in range(dim):
            acc = rhs[dim * p + a]
            if p + 1 < n_beads:
                for c in range(dim):
                    acc -= blocks[p, 3, a, c] * rhs[dim * (p + 1) + c]
            if p + 2 < n_beads:
                for c in range(dim):
                    acc -= blocks[p, 4, a, c] * rhs[dim * (p + 2) + c]
            z[a] = acc
        for a in range(dim):
            acc = blocks[p, 2, a, 0] * z[0]
            for c in range(1, dim):
                acc += blocks[p, 2, a, c] * z[c]
            rhs[dim * p + a] = acc


__all__ = ["PIVOT_FLOOR", "block_lu", "block_solve", "newton_blocks"]
