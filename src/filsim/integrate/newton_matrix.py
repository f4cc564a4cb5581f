"""The implicit methods' Newton matrix ``diag * I - J``: built, factored by blocks or banded.

Both the NDF (:mod:`.bdf`) and Radau IIA (:mod:`.radau`) solve with
``diag * I - J`` for the banded Jacobian ``J`` of :mod:`filsim.model.jacobian`
(``diag`` is complex for Radau's complex pair). The first choice is the
block-pentadiagonal LU of :mod:`.blocks`; if one of its pivot blocks is
singular the same matrix goes to the threshold-pivoted banded LU of
:mod:`.banded`. :func:`assemble_and_factor` returns which one holds the
factors, and :func:`solve` takes that answer.

Why the planar filament has its own assembly (:func:`planar_newton_blocks`):
building the band Jacobian and then copying it into blocks cost 2.3 times
as much as writing the blocks directly (12.7 against 5.6 us at N = 256 on a
shared machine where a right-hand side took 3.6 us), and the Jacobian is
the largest part of a step after the factorisation. A step assembles and
factors in one pass (:func:`planar_newton_lu`), which gives the two passes'
factors to the bit.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..model.jacobian import W_LOCAL, approximate_jacobian, jacobian_band_tension_from
from ..model.rhs import (
    FLOW_NONE,
    I_DIM,
    I_FLOW,
    P_KBEND,
    P_KSTRETCH,
    P_MU0,
    P_REST,
    shear_rate_at,
)
from ._common import C_JAC, C_LU, C_SOLVE
from .banded import PIVOT_THRESHOLD, any_interchange, band_lu, band_solve_known, iteration_matrix
from .blocks import block_lu, block_solve, newton_blocks, planar_inverse

FACTOR_FAILED = 0
FACTOR_BLOCKS = 1
FACTOR_BAND = 2


@njit(cache=True, error_model="numpy")
def assemble_and_factor(
    t,
    positions,
    tension_positions,
    fparams,
    iparams,
    w_kind,
    diag,
    blocks,
    jac,
    row_sums,
    lu,
    pivots,
    row_end,
    use_band,
    counters,
):
    """Build ``diag * I - J`` and factor it; return FACTOR_BLOCKS, FACTOR_BAND or
    FACTOR_FAILED (singular both ways).

    ``J`` is the matrix ``w_kind`` names (:func:`filsim.model.jacobian.approximate_jacobian`)
    at ``positions``; for ``W_LOCAL`` the springs' tension comes from
    ``tension_positions`` (:func:`filsim.model.jacobian.jacobian_band_tension_from`;
    pass ``positions`` for the plain Jacobian). ``use_band`` skips the block
    LU. Scratch: ``jac`` (n, 2 half + 1), ``row_sums`` (n_beads, dim, dim),
    ``lu`` (n, 3 half + 1) of ``diag``'s type, like ``blocks``.
    """
    n_beads = blocks.shape[0]
    dim = iparams[I_DIM]
    counters[C_JAC] += 1
    counters[C_LU] += 1
    planar = dim == 2 and w_kind == W_LOCAL
    if planar and not use_band:
        if planar_newton_lu(t, positions, tension_positions, fparams, iparams, diag, blocks) == 0:
            return FACTOR_BLOCKS
    if w_kind == W_LOCAL:
        jacobian_band_tension_from(t, positions, tension_positions, fparams, iparams, jac)
    else:
        approximate_jacobian(t, positions, fparams, iparams, w_kind, row_sums, jac)
    return factor(jac, diag, blocks, lu, pivots, row_end, n_beads, dim, use_band or planar)


@njit(cache=True, error_model="numpy")
def factor(jac, diag, blocks, lu, pivots, row_end, n_beads, dim, use_band):
    """Factor ``diag * I - J`` for ``J`` in band storage ``jac`` (as
    :func:`assemble_and_factor`, which counts the work)."""
    if not use_band:
        newton_blocks(jac, diag, blocks, n_beads, dim)
        if block_lu(blocks, n_beads, dim) == 0:
            return FACTOR_BLOCKS
    n = n_beads * dim
    half = 3 * dim - 1
    iteration_matrix(jac, diag, lu, n, half, True)
    if band_lu(lu, n, half, half, pivots, row_end, PIVOT_THRESHOLD) != 0:
        return FACTOR_FAILED
    return FACTOR_BAND


@njit(cache=True, error_model="numpy")
def solve(mode, blocks, lu, pivots, row_end, n_beads, dim, rhs, counters):
    """Overwrite ``rhs`` with the solution for the factors ``factor`` left (``mode``)."""
    counters[C_SOLVE] += 1
    if mode == FACTOR_BLOCKS:
        block_solve(blocks, n_beads, dim, rhs)
    else:
        n = n_beads * dim
        band_solve_known(lu, n, 3 * dim - 1, pivots, row_end, rhs, any_interchange(pivots, n))


@njit(cache=True, error_model="numpy")
def planar_bond_hessian(positions, tension_positions, fparams):
    """The bond Hessian of a planar filament (times -mu0), by blocks: ``(dd, oo)``.

    ``dd[:, i + 1]`` is bond ``i``'s own block and ``oo[:, j + 1]`` the
    coupling of bonds ``j - 1`` and ``j`` (joint ``j``), by component: ``oo``
    (xx, xy, yx, yy), ``dd`` (xx, xy, yy: the block is symmetric), zero around
    the ends. The springs' tension comes from
    ``tension_positions``, everything else from ``positions``
    (:func:`planar_newton_blocks`).

    Each pass writes its own arrays (components first), so that no pass
    reads what the one before it is still writing: the joints' terms go to
    the two bonds they touch only in the pass after, in the same order of
    addition (stretch, then the joint before, then the joint after). That
    took the assembly from 5.6 to 4.6 us at N = 256, with the same result to
    the bit.
    """
    n_bonds = positions.shape[0] // 2 - 1
    mu0 = fparams[P_MU0]
    kb = mu0 * fparams[P_KBEND]
    ks = mu0 * fparams[P_KSTRETCH]
    rest = fparams[P_REST]
    ux = np.empty(n_bonds)
    uy = np.empty(n_bonds)
    inv_l = np.empty(n_bonds)
    sa = np.empty(n_bonds)
    sb = np.empty(n_bonds)
    for i in range(n_bonds):
        bx = positions[2 * i + 2] - positions[2 * i]
        by = positions[2 * i + 3] - positions[2 * i + 1]
        length = np.sqrt(bx * bx + by * by)
        il = 1.0 / length
        ux[i] = bx * il
        uy[i] = by * il
        inv_l[i] = il
        tx = tension_positions[2 * i + 2] - tension_positions[2 * i]
        ty = tension_positions[2 * i + 3] - tension_positions[2 * i + 1]
        ratio = rest / np.sqrt(tx * tx + ty * ty)
        sa[i] = -ks * ratio
        sb[i] = -ks * (1.0 - ratio)
    # per joint j (1 .. n_bonds - 1), between bond j - 1 (u, normal m) and bond j (v,
    # normal w): its terms in the blocks of bond j - 1 (t11) and bond j (t22), and the
    # coupling O of the two bonds; stored (xx, xy, yx, yy) by component, zero around the
    # ends. The bond Hessian's own blocks are symmetric: t11, t22 and dd hold xx, xy, yy.
    t11 = np.zeros((3, n_bonds + 1))
    t22 = np.zeros((3, n_bonds + 1))
    oo = np.zeros((4, n_bonds + 3))
    for j in range(1, n_bonds):
        u0 = ux[j - 1]
        u1 = uy[j - 1]
        v0 = ux[j]
        v1 = uy[j]
        m0 = -u1
        m1 = u0
        w0 = -v1
        w1 = v0
        dot = u0 * v0 + u1 * v1
        s_uv = m0 * v0 + m1 * v1  # (I - u u^T) v = s_uv m
        s_vu = w0 * u0 + w1 * u1  # (I - v v^T) u = s_vu w
        c11 = -kb * inv_l[j - 1] * inv_l[j - 1]
        c22 = -kb * inv_l[j] * inv_l[j]
        c12 = kb * inv_l[j - 1] * inv_l[j] * (m0 * w0 + m1 * w1)  # P_u P_v = (m.w) m w^T
        # c11 [dot m m^T + s_uv (u m^T + m u^T)], c22 likewise
        t11[0, j] = c11 * (dot * m0 * m0 + 2.0 * s_uv * u0 * m0)
        t11[1, j] = c11 * (dot * m0 * m1 + s_uv * (u0 * m1 + m0 * u1))
        t11[2, j] = c11 * (dot * m1 * m1 + 2.0 * s_uv * u1 * m1)
        t22[0, j] = c22 * (dot * w0 * w0 + 2.0 * s_vu * v0 * w0)
        t22[1, j] = c22 * (dot * w0 * w1 + s_vu * (v0 * w1 + w0 * v1))
        t22[2, j] = c22 * (dot * w1 * w1 + 2.0 * s_vu * v1 * w1)
        oo[0, j + 1] = c12 * m0 * w0
        oo[1, j + 1] = c12 * m0 * w1
        oo[2, j + 1] = c12 * m1 * w0
        oo[3, j + 1] = c12 * m1 * w1
    # the bond Hessian (times -mu0) D of bond i, at dd[:, i + 1]: its spring
    # -ks [ratio u u^T + (1 - ratio) I], then joint i's term, then joint i + 1's
    dd = np.zeros((3, n_bonds + 2))
    for i in range(n_bonds):
        a = sa[i]
        b = sb[i]
        d0 = a * ux[i] * ux[i] + b
        d1 = a * ux[i] * uy[i]
        d3 = a * uy[i] * uy[i] + b
        if i >= 1:
            d0 += t22[0, i]
            d1 += t22[1, i]
            d3 += t22[2, i]
        if i + 1 <= n_bonds - 1:
            d0 += t11[0, i + 1]
            d1 += t11[1, i + 1]
            d3 += t11[2, i + 1]
        dd[0, i + 1] = d0
        dd[1, i + 1] = d1
        dd[2, i + 1] = d3
    return dd, oo


@njit(cache=True, error_model="numpy")
def planar_newton_blocks(t, positions, tension_positions, fparams, iparams, diag, blocks):
    """Write ``diag * I - J`` of a planar (dim 2) filament with local drag into ``blocks``.

    ``J`` is :func:`filsim.model.jacobian.jacobian_band_tension_from` (the
    springs' tension from ``tension_positions``, all else from
    ``positions``), assembled here straight into the blocks: with ``n`` the
    unit normal of a bond, the projector ``I - u u^T`` is ``n n^T`` in the
    plane, so a joint's blocks need no 2x2 products. Same terms as the
    banded Jacobian (a test compares the two), about half its cost.
    """
    n_beads = blocks.shape[0]
    dd, oo = planar_bond_hessian(positions, tension_positions, fparams)
    flow_kind = iparams[I_FLOW]
    gdot = shear_rate_at(t, fparams, flow_kind) if flow_kind != FLOW_NONE else 0.0
    for p in range(n_beads):
        for j in range(5):
            b00, b01, b10, b11 = _bead_block(dd, oo, p, j, diag, gdot)
            _store(blocks, p, j, b00, b01, b10, b11)


@njit(cache=True, error_model="numpy", inline="always")
def _bead_block(dd, oo, p, j, diag, gdot):
    """Block ``(p, p - 2 + j)`` of ``diag * I - J`` as ``(00, 01, 10, 11)``, from the bond
    Hessian (:func:`planar_bond_hessian`): ``J_pq = H_{p-1,q-1} - H_{p-1,q} - H_{p,q-1} +
    H_{p,q}`` (see :func:`filsim.model.jacobian.jacobian_band`), and ``gdot`` the shear's
    one-sided entry. Blocks outside the matrix come out zero."""
    # dd[:, p] is bond p - 1, dd[:, p + 1] bond p; oo[:, p + 1] couples bonds p - 1 and p
    if j == 0:
        return oo[0, p], oo[2, p], oo[1, p], oo[3, p]
    if j == 1:
        return (
            -(oo[0, p] - dd[0, p] + oo[0, p + 1]),
            -(oo[2, p] - dd[1, p] + oo[2, p + 1]),
            -(oo[1, p] - dd[1, p] + oo[1, p + 1]),
            -(oo[3, p] - dd[2, p] + oo[3, p + 1]),
        )
    if j == 2:
        return (
            -(dd[0, p] + dd[0, p + 1] - oo[0, p + 1] - oo[0, p + 1]) + diag,
            -(dd[1, p] + dd[1, p + 1] - oo[1, p + 1] - oo[2, p + 1]) - gdot,
            -(dd[1, p] + dd[1, p + 1] - oo[2, p + 1] - oo[1, p + 1]),
            -(dd[2, p] + dd[2, p + 1] - oo[3, p + 1] - oo[3, p + 1]) + diag,
        )
    if j == 3:
        return (
            -(oo[0, p + 1] - dd[0, p + 1] + oo[0, p + 2]),
            -(oo[1, p + 1] - dd[1, p + 1] + oo[1, p + 2]),
            -(oo[2, p + 1] - dd[1, p + 1] + oo[2, p + 2]),
            -(oo[3, p + 1] - dd[2, p + 1] + oo[3, p + 2]),
        )
    return oo[0, p + 2], oo[1, p + 2], oo[2, p + 2], oo[3, p + 2]


@njit(cache=True, error_model="numpy")
def planar_newton_lu(t, positions, tension_positions, fparams, iparams, diag, blocks):
    """:func:`planar_newton_blocks` and :func:`~.blocks.block_lu` in one pass: the same
    factors in ``blocks``, to the bit, and the same return value (0, or ``p + 1`` for a
    singular pivot block of bead ``p``).

    Why: the LU reads each block once, right after it would have been written, so
    here it takes the block straight from the bond Hessian, and the rows it is
    still updating (bead k's pivot and its coupling to bead k + 1, bead k + 1's
    coupling to bead k and its pivot) stay in scalars instead of going through
    memory. Assembly and LU took 9.6 us together at N = 256, against 10.3 us
    apart.
    """
    n_beads = blocks.shape[0]
    if n_beads < 3:
        planar_newton_blocks(t, positions, tension_positions, fparams, iparams, diag, blocks)
        return block_lu(blocks, n_beads, 2)
    dd, oo = planar_bond_hessian(positions, tension_positions, fparams)
    flow_kind = iparams[I_FLOW]
    gdot = shear_rate_at(t, fparams, flow_kind) if flow_kind != FLOW_NONE else 0.0
    # the blocks that the elimination does not touch before it stores them
    for p in range(2):
        for j in range(2 - p):
            b00, b01, b10, b11 = _bead_block(dd, oo, p, j, diag, gdot)
            _store(blocks, p, j, b00, b01, b10, b11)
    # row k: pivot p.., coupling u.. to k + 1; row k + 1: a.. to k, b.. its pivot, c.. to
    # k + 2; each as updated by the eliminations so far
    p00, p01, p10, p11 = _bead_block(dd, oo, 0, 2, diag, gdot)
    u00, u01, u10, u11 = _bead_block(dd, oo, 0, 3, diag, gdot)
    a00, a01, a10, a11 = _bead_block(dd, oo, 1, 1, diag, gdot)
    b00, b01, b10, b11 = _bead_block(dd, oo, 1, 2, diag, gdot)
    c00, c01, c10, c11 = _bead_block(dd, oo, 1, 3, diag, gdot)
    for k in range(n_beads):
        singular, q00, q01, q10, q11 = planar_inverse(p00, p01, p10, p11)
        if singular:
            return k + 1
        w00, w01, w10, w11 = _bead_block(dd, oo, k, 4, diag, gdot)
        _store(blocks, k, 2, q00, q01, q10, q11)
        _store(blocks, k, 3, u00, u01, u10, u11)
        _store(blocks, k, 4, w00, w01, w10, w11)
        if k + 1 >= n_beads:
            break
        # L_{k+1,k} = A_{k+1,k} D_k^-1; bead k+1's pivot and coupling to k+2 lose L U_k
        l00 = a00 * q00 + a01 * q10
        l01 = a00 * q01 + a01 * q11
        l10 = a10 * q00 + a11 * q10
        l11 = a10 * q01 + a11 * q11
        _store(blocks, k + 1, 1, l00, l01, l10, l11)
        n00 = b00 - (l00 * u00 + l01 * u10)
        n01 = b01 - (l00 * u01 + l01 * u11)
        n10 = b10 - (l10 * u00 + l11 * u10)
        n11 = b11 - (l10 * u01 + l11 * u11)
        if k + 2 < n_beads:
            c00 -= l00 * w00 + l01 * w10
            c01 -= l00 * w01 + l01 * w11
            c10 -= l10 * w00 + l11 * w10
            c11 -= l10 * w01 + l11 * w11
            # bead k+2, new to the elimination: L_{k+2,k}, then its blocks to k+1, k+2
            x00, x01, x10, x11 = _bead_block(dd, oo, k + 2, 0, diag, gdot)
            m00 = x00 * q00 + x01 * q10
            m01 = x00 * q01 + x01 * q11
            m10 = x10 * q00 + x11 * q10
            m11 = x10 * q01 + x11 * q11
            _store(blocks, k + 2, 0, m00, m01, m10, m11)
            x00, x01, x10, x11 = _bead_block(dd, oo, k + 2, 1, diag, gdot)
            y00, y01, y10, y11 = _bead_block(dd, oo, k + 2, 2, diag, gdot)
            a00 = x00 - (m00 * u00 + m01 * u10)
            a01 = x01 - (m00 * u01 + m01 * u11)
            a10 = x10 - (m10 * u00 + m11 * u10)
            a11 = x11 - (m10 * u01 + m11 * u11)
            b00 = y00 - (m00 * w00 + m01 * w10)
            b01 = y01 - (m00 * w01 + m01 * w11)
            b10 = y10 - (m10 * w00 + m11 * w10)
            b11 = y11 - (m10 * w01 + m11 * w11)
            next00, next01, next10, next11 = _bead_block(dd, oo, k + 2, 3, diag, gdot)
        else:
            next00 = next01 = next10 = next11 = 0.0
        p00, p01, p10, p11 = n00, n01, n10, n11
        u00, u01, u10, u11 = c00, c01, c10, c11
        c00, c01, c10, c11 = next00, next01, next10, next11
    return 0


@njit(cache=True, error_model="numpy", inline="always")
def _store(blocks, p, j, b00, b01, b10, b11):
    blocks[p, j, 0, 0] = b00
    blocks[p, j, 0, 1] = b01
    blocks[p, j, 1, 0] = b10
    blocks[p, j, 1, 1] = b11


__all__ = [
    "FACTOR_BAND",
    "FACTOR_BLOCKS",
    "FACTOR_FAILED",
    "assemble_and_factor",
    "factor",
    "planar_bond_hessian",
    "planar_newton_blocks",
    "planar_newton_lu",
    "solve",
]
