"""Analytic banded Jacobian ``df/dR`` of the local-drag right-hand side.

With interleaved coordinates, bead ``i`` interacts with beads ``i-2 .. i+2``,
so the Jacobian has lower and upper bandwidth ``3 * dim - 1`` (5 in 2-D,
8 in 3-D). Band storage is row-major: ``jac[r, half + c - r]`` holds
``df_r / dR_c`` for ``|c - r| <= half``; arrays may be wider than
``2 * half + 1`` (the LU factorisation needs room for fill-in), and only the
columns ``0 .. 2 * half`` are written.

The Hessian of the elastic energy is assembled from per-joint and per-bond
second derivatives with respect to bond vectors ``b`` (``u = b/|b|``,
``P = I - u u^T``):

* bending joint ``E = k_bend (1 - u . v)`` between bonds ``b1`` (``u``) and
  ``b2`` (``v``)::

      d2E/db1 db1 = k_bend/l1^2 [ (u.v) P1 + u (P1 v)^T + (P1 v) u^T ]
      d2E/db1 db2 = -k_bend/(l1 l2) P1 P2
      d2E/db2 db2 = k_bend/l2^2 [ (u.v) P2 + v (P2 u)^T + (P2 u) v^T ]

* stretching bond ``S = k_stretch/2 (l - a)^2``::

      d2S/db db = k_stretch [ (a/l) u u^T + (1 - a/l) I ]

and mapped to beads with ``b_i = R_{i+1} - R_i``. The flow adds
``d(U_x)/dy = gdot(t)`` on each bead's diagonal block.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .forces import bond_geometry
from .mobility import rpy_block_row_sums
from .rhs import (
    DRAG_ROTNE_PRAGER,
    FLOW_NONE,
    I_DIM,
    I_DRAG,
    I_FLOW,
    I_NBEADS,
    P_KBEND,
    P_KSTRETCH,
    P_MU0,
    P_RADIUS,
    P_REST,
    P_VISCOSITY,
    shear_rate_at,
)


def half_bandwidth(dim: int) -> int:
    """Lower (= upper) bandwidth of the Jacobian for ``dim`` components."""
    return 3 * dim - 1


@njit(cache=True, error_model="numpy")
def jacobian_band(t, positions, fparams, iparams, jac):
    """Write ``df/dR`` of :func:`filsim.model.rhs.rhs` into band storage ``jac``."""
    # the body is inlined with the dimension as a constant, so that the
    # small per-bead loops over components unroll
    if iparams[I_DIM] == 2:
        _jacobian_band_body(t, positions, positions, False, fparams, iparams, jac, 2)
    else:
        _jacobian_band_body(t, positions, positions, False, fparams, iparams, jac, 3)


@njit(cache=True, error_model="numpy")
def jacobian_band_tension_from(t, positions, tension_positions, fparams, iparams, jac):
    """:func:`jacobian_band` at ``positions`` with the springs' tension from ``tension_positions``.

    Only the springs' transverse stiffness ``k_stretch (1 - a/l)`` (tension over
    length) changes: ``l`` is the bond length in ``tension_positions``. Why an
    implicit solver wants this: with stiff springs the physical extension
    ``l - a`` is tiny, so a predicted state whose bond lengths are off by its
    own truncation error has a tension that is wrong by a large factor, often
    in sign; a Newton matrix built from it is far from the true one. The
    bond directions, bending and flow terms still come from ``positions``.
    """
    if iparams[I_DIM] == 2:
        _jacobian_band_body(t, positions, tension_positions, True, fparams, iparams, jac, 2)
    else:
        _jacobian_band_body(t, positions, tension_positions, True, fparams, iparams, jac, 3)


@njit(cache=True, error_model="numpy", inline="always")
def _jacobian_band_body(t, positions, tension_positions, split_tension, fparams, iparams, jac, dim):
    n_beads = iparams[I_NBEADS]
    half = 3 * dim - 1
    n = n_beads * dim
    n_bonds = n_beads - 1
    mu0 = fparams[P_MU0]
    k_bend = fparams[P_KBEND]
    k_stretch = fparams[P_KSTRETCH]
    rest = fparams[P_REST]
    unit_bonds = np.empty((n_bonds, dim))
    bond_lengths = np.empty(n_bonds)
    bond_geometry(positions, n_beads, dim, unit_bonds, bond_lengths)

    # The Jacobian is -mu0 times the Hessian. First the Hessian with respect to
    # the bond vectors, scaled by -mu0: it is block tridiagonal, with
    # bond_diag[i + 1] = block (i, i) and bond_off[i + 2] = block (i, i + 1);
    # the zero blocks around the ends make every bead row below the same formula.
    bond_diag = np.zeros((n_bonds + 2, dim, dim))
    bond_off = np.zeros((n_bonds + 2, dim, dim))
    # one division per bond; the joints below use products of these
    inv_lengths = np.empty(n_bonds)
    for i in range(n_bonds):
        inv_lengths[i] = 1.0 / bond_lengths[i]
    for i in range(n_bonds):
        # rest / l of the spring, l from tension_positions where asked
        inv_l = inv_lengths[i]
        if split_tension:
            norm2 = 0.0
            for c in range(dim):
                diff = tension_positions[dim * (i + 1) + c] - tension_positions[dim * i + c]
                norm2 += diff * diff
            inv_l = 1.0 / np.sqrt(norm2)
        ratio = rest * inv_l
        for a in range(dim):
            for b in range(dim):
                val = ratio * unit_bonds[i, a] * unit_bonds[i, b]
                if a == b:
                    val += 1.0 - ratio
                bond_diag[i + 1, a, b] = -mu0 * k_stretch * val

    proj_u = np.empty((dim, dim))
    proj_v = np.empty((dim, dim))
    pu_v = np.empty(dim)
    pv_u = np.empty(dim)
    for j in range(1, n_beads - 1):
        inv_l1 = inv_lengths[j - 1]
        inv_l2 = inv_lengths[j]
        dot = 0.0
        for c in range(dim):
            dot += unit_bonds[j - 1, c] * unit_bonds[j, c]
        for a in range(dim):
            ua = unit_bonds[j - 1, a]
            va = unit_bonds[j, a]
            pu_v[a] = va - dot * ua
            pv_u[a] = ua - dot * va
            for b in range(dim):
                delta = 1.0 if a == b else 0.0
                proj_u[a, b] = delta - ua * unit_bonds[j - 1, b]
                proj_v[a, b] = delta - va * unit_bonds[j, b]
        c11 = -mu0 * k_bend * inv_l1 * inv_l1
        c22 = -mu0 * k_bend * inv_l2 * inv_l2
        c12 = mu0 * k_bend * inv_l1 * inv_l2
        for a in range(dim):
            ua = unit_bonds[j - 1, a]
            va = unit_bonds[j, a]
            for b in range(dim):
                ub = unit_bonds[j - 1, b]
                vb = unit_bonds[j, b]
                bond_diag[j, a, b] += c11 * (dot * proj_u[a, b] + ua * pu_v[b] + pu_v[a] * ub)
                bond_diag[j + 1, a, b] += c22 * (dot * proj_v[a, b] + va * pv_u[b] + pv_u[a] * vb)
                acc = 0.0
                for c in range(dim):
                    acc += proj_u[a, c] * proj_v[c, b]
                bond_off[j + 1, a, b] = c12 * acc

    # Then the beads, through b_i = R_{i+1} - R_i: with H the bond blocks,
    # J_pq = H_{p-1,q-1} - H_{p-1,q} - H_{p,q-1} + H_{p,q}. Bead p's row gets
    # the blocks of beads p-2 .. p+2 (D = diagonal block, O = block (i, i+1)):
    #   q = p-2: -O_{p-2}^T           q = p-1: O_{p-2}^T - D_{p-1} + O_{p-1}^T
    #   q = p:   D_{p-1} + D_p - O_{p-1} - O_{p-1}^T
    #   q = p+1: O_{p-1} - D_p + O_p   q = p+2: -O_p
    # Each band cell is written once; the cells no block reaches are zero.
    for r in range(n):
        for k in range(2 * half + 1):
            jac[r, k] = 0.0
    for p in range(n_beads):
        # padded indices: D_i = bond_diag[i + 1], O_i = bond_off[i + 2]
        for a in range(dim):
            r = dim * p + a
            for b in range(dim):
                o_mm = bond_off[p, b, a]  # O_{p-2}^T
                o_m = bond_off[p + 1, a, b]  # O_{p-1}
                o_m_t = bond_off[p + 1, b, a]  # O_{p-1}^T
                o_0 = bond_off[p + 2, a, b]  # O_p
                d_m = bond_diag[p, a, b]  # D_{p-1}
                d_0 = bond_diag[p + 1, a, b]  # D_p
                if p >= 2:
                    jac[r, half - 2 * dim + b - a] = -o_mm
                if p >= 1:
                    jac[r, half - dim + b - a] = o_mm - d_m + o_m_t
                jac[r, half + b - a] = d_m + d_0 - o_m - o_m_t
                if p + 1 < n_beads:
                    jac[r, half + dim + b - a] = o_m - d_0 + o_0
                if p + 2 < n_beads:
                    jac[r, half + 2 * dim + b - a] = -o_0

    flow_kind = iparams[I_FLOW]
    if flow_kind != FLOW_NONE:
        gdot = shear_rate_at(t, fparams, flow_kind)
        for i in range(n_beads):
            r = dim * i
            jac[r, half + 1] += gdot


@njit(cache=True, error_model="numpy")
def band_to_dense(jac, n, half):
    """Dense copy of a band matrix (for tests and small problems)."""
    dense = np.zeros((n, n))
    for r in range(n):
        for c in range(max(0, r - half), min(n, r + half + 1)):
            dense[r, c] = jac[r, half + c - r]
    return dense


# The matrix W a linearly implicit step factors (approximate_jacobian). AUTO is
# what ros34pw2 uses; Rosenbrock tableaus need W_LOCAL, the exact local-drag Jacobian.
W_AUTO = -1
W_LOCAL = 0  # jacobian_band as it is: exact for local drag, mu0-scaled for RPY
W_ROW_SUM = 1  # jacobian_band with each bead's rows scaled by D_i / mu0
W_ZERO = 2  # W = 0: the method becomes an explicit 4-stage Runge-Kutta method


@njit(cache=True, error_model="numpy")
def approximate_jacobian(t, y, fparams, iparams, w_kind, row_sums, jac):
    """Write the W-method's ``W`` for ``w_kind`` (module docstring) into band storage ``jac``.

    ``row_sums`` is (n_beads, dim, dim) scratch for the RPY block row sums.
    ``W_AUTO`` is ``W_ROW_SUM`` for RPY drag and ``W_LOCAL`` otherwise.
    """
    n_beads = iparams[I_NBEADS]
    dim = iparams[I_DIM]
    half = 3 * dim - 1
    n = n_beads * dim
    if w_kind == W_AUTO:
        w_kind = W_ROW_SUM if iparams[I_DRAG] == DRAG_ROTNE_PRAGER else W_LOCAL
    if w_kind == W_ZERO:
        for r in range(n):
            for k in range(2 * half + 1):
                jac[r, k] = 0.0
        return
    jacobian_band(t, y, fparams, iparams, jac)
    if w_kind != W_ROW_SUM:
        return
    flow_kind = iparams[I_FLOW]
    gdot = shear_rate_at(t, fparams, flow_kind) if flow_kind != FLOW_NONE else 0.0
    rpy_block_row_sums(y, n_beads, dim, fparams[P_VISCOSITY], fparams[P_RADIUS], row_sums)
    inv_mu0 = 1.0 / fparams[P_MU0]
    old = np.empty(dim)
    for i in range(n_beads):
        r0 = dim * i
        jac[r0, half + 1] -= gdot
        # bead i couples to beads i-2 .. i+2: these columns lie in every row's band
        for col in range(max(0, r0 - 2 * dim), min(n, r0 + 3 * dim)):
            for b in range(dim):
                old[b] = jac[r0 + b, half + col - r0 - b]
            for a in range(dim):
                acc = 0.0
                for b in range(dim):
                    acc += row_sums[i, a, b] * old[b]
                jac[r0 + a, half + col - r0 - a] = acc * inv_mu0
        jac[r0, half + 1] += gdot
