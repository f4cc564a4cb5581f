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
the largest part of a step after the factorisation.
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
from .blocks import block_lu, block_solve, newton_blocks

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
        planar_newton_blocks(t, positions, tension_positions, fparams, iparams, diag, blocks)
        if block_lu(blocks, n_beads, dim) == 0:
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
    n_bonds = n_beads - 1
    mu0 = fparams[P_MU0]
    kb = mu0 * fparams[P_KBEND]
    ks = mu0 * fparams[P_KSTRETCH]
    rest = fparams[P_REST]
    # bond frames u = (ux, uy), n = (-uy, ux) and lengths
    ux = np.empty(n_bonds)
    uy = np.empty(n_bonds)
    inv_l = np.empty(n_bonds)
    # the bond Hessian (times -mu0): D[i + 1] = block (i, i), O[i + 2] = block (i, i + 1),
    # zero blocks around the ends (the last bead reads O[n_bonds + 2]); stored as
    # (xx, xy, yx, yy)
    dd = np.zeros((n_bonds + 2, 4))
    oo = np.zeros((n_bonds + 3, 4))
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
        # -ks [ratio u u^T + (1 - ratio) I]
        a = -ks * ratio
        b = -ks * (1.0 - ratio)
        dd[i + 1, 0] = a * ux[i] * ux[i] + b
        dd[i + 1, 1] = a * ux[i] * uy[i]
        dd[i + 1, 2] = a * ux[i] * uy[i]
        dd[i + 1, 3] = a * uy[i] * uy[i] + b
    for j in range(1, n_bonds):
        # joint between bond j-1 (u, normal m) and bond j (v, normal w)
        u0, u1 = ux[j - 1], uy[j - 1]
        v0, v1 = ux[j], uy[j]
        m0, m1 = -u1, u0
        w0, w1 = -v1, v0
        dot = u0 * v0 + u1 * v1
        s_uv = m0 * v0 + m1 * v1  # (I - u u^T) v = s_uv m
        s_vu = w0 * u0 + w1 * u1  # (I - v v^T) u = s_vu w
        c11 = -kb * inv_l[j - 1] * inv_l[j - 1]
        c22 = -kb * inv_l[j] * inv_l[j]
        c12 = kb * inv_l[j - 1] * inv_l[j] * (m0 * w0 + m1 * w1)  # P_u P_v = (m.w) m w^T
        # c11 [dot m m^T + s_uv (u m^T + m u^T)]
        dd[j, 0] += c11 * (dot * m0 * m0 + 2.0 * s_uv * u0 * m0)
        cross = c11 * (dot * m0 * m1 + s_uv * (u0 * m1 + m0 * u1))
        dd[j, 1] += cross
        dd[j, 2] += cross
        dd[j, 3] += c11 * (dot * m1 * m1 + 2.0 * s_uv * u1 * m1)
        dd[j + 1, 0] += c22 * (dot * w0 * w0 + 2.0 * s_vu * v0 * w0)
        cross = c22 * (dot * w0 * w1 + s_vu * (v0 * w1 + w0 * v1))
        dd[j + 1, 1] += cross
        dd[j + 1, 2] += cross
        dd[j + 1, 3] += c22 * (dot * w1 * w1 + 2.0 * s_vu * v1 * w1)
        oo[j + 1, 0] = c12 * m0 * w0
        oo[j + 1, 1] = c12 * m0 * w1
        oo[j + 1, 2] = c12 * m1 * w0
        oo[j + 1, 3] = c12 * m1 * w1
    # beads: J_pq = H_{p-1,q-1} - H_{p-1,q} - H_{p,q-1} + H_{p,q} (see jacobian_band),
    # written as -J with diag added on the diagonal
    flow_kind = iparams[I_FLOW]
    gdot = shear_rate_at(t, fparams, flow_kind) if flow_kind != FLOW_NONE else 0.0
    for p in range(n_beads):
        for a in range(2):
            for b in range(2):
                e = 2 * a + b
                et = 2 * b + a  # the transposed entry
                o_mm_t = oo[p, et]  # O_{p-2}^T
                o_m = oo[p + 1, e]  # O_{p-1}
                o_m_t = oo[p + 1, et]  # O_{p-1}^T
                o_0 = oo[p + 2, e]  # O_p
                d_m = dd[p, e]  # D_{p-1}
                d_0 = dd[p + 1, e]  # D_p
                blocks[p, 0, a, b] = o_mm_t
                blocks[p, 1, a, b] = -(o_mm_t - d_m + o_m_t)
                blocks[p, 2, a, b] = -(d_m + d_0 - o_m - o_m_t)
                blocks[p, 3, a, b] = -(o_m - d_0 + o_0)
                blocks[p, 4, a, b] = o_0
        blocks[p, 2, 0, 0] += diag
        blocks[p, 2, 1, 1] += diag
        blocks[p, 2, 0, 1] -= gdot


__all__ = [
    "FACTOR_BAND",
    "FACTOR_BLOCKS",
    "FACTOR_FAILED",
    "assemble_and_factor",
    "factor",
    "planar_newton_blocks",
    "solve",
]
